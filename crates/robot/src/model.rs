//! Robot models: the [`RobotModel`] trait of (1)-(2) and the paper's 2-DOF arm (docs/model.md §1.1).

use crate::fastmath::{sin_cos, sin_cos2};
use crate::{Matrix, Vector};
use lanes::{Isa, Vf64};
use serde::{Deserialize, Serialize};

/// Rigid-arm dynamics (1) `M(q) q'' + C(q, q') q' + g(q) + f(q') = tau` with friction (2).
///
/// Angles in rad, velocities in rad/s, torques in N m. `C` must come from the Christoffel
/// symbols of the first kind, so that `M' = C + C^T` (5)-(6).
pub trait RobotModel<const N: usize>: Send + Sync {
    /// Inertia matrix M(q), kg m^2; symmetric positive definite.
    fn mass_matrix(&self, q: &Vector<N>) -> Matrix<N>;
    /// Coriolis/centrifugal matrix C(q, q') (Christoffel), N m s/rad.
    fn coriolis_matrix(&self, q: &Vector<N>, qd: &Vector<N>) -> Matrix<N>;
    /// C(q, q') q', N m.
    fn coriolis_times_qd(&self, q: &Vector<N>, qd: &Vector<N>) -> Vector<N>;
    /// Gravity torque g(q), N m.
    fn gravity(&self, q: &Vector<N>) -> Vector<N>;
    /// Diagonal of the viscous friction matrix Fv, N m s/rad.
    fn viscous(&self) -> Vector<N>;
    /// Diagonal of the Coulomb friction matrix Fc, N m (zeros if Coulomb friction is off).
    fn coulomb(&self) -> Vector<N>;
    /// Friction (2): `Fv q' + Fc sgn(q')`, N m, with sgn(0) = 0.
    fn friction(&self, qd: &Vector<N>) -> Vector<N> {
        let fv = self.viscous();
        let fc = self.coulomb();
        Vector::<N>::from_fn(|i, _| fv[i] * qd[i] + fc[i] * sgn(qd[i]))
    }
    /// Feedforward of (11)/(16): `M(q) qdd + C(q, qd) qd + g(q) + Fv qd` (viscous only), N m.
    /// Called with the desired trajectory (q = qd(t), qd = qd'(t), qdd = qd''(t)).
    fn feedforward(&self, q: &Vector<N>, qd: &Vector<N>, qdd: &Vector<N>) -> Vector<N> {
        self.mass_matrix(q) * qdd
            + self.coriolis_times_qd(q, qd)
            + self.gravity(q)
            + self.viscous().component_mul(qd)
    }
    /// (1) solved for q'': `M^-1 (tau - C q' - g - f(q'))`, rad/s^2.
    fn forward_dynamics(&self, q: &Vector<N>, qd: &Vector<N>, tau: &Vector<N>) -> Vector<N> {
        let rhs = tau - self.coriolis_times_qd(q, qd) - self.gravity(q) - self.friction(qd);
        let m = self.mass_matrix(q);
        match m.cholesky() {
            Some(ch) => ch.solve(&rhs),
            None => Vector::<N>::repeat(f64::NAN),
        }
    }
    /// The paper's 2-DOF arm behind this model, if it is one: the simulator then runs its
    /// specialised 2-joint loop (same dynamics, plain arrays). Default `None` (the generic
    /// loop); only [`TwoLinkArm`] and the pointer forwardings return `Some`.
    fn as_two_link(&self) -> Option<&TwoLinkArm> {
        None
    }
    /// The serial chain behind this model, if it is one: the lockstep simulator then steps
    /// several candidates through its K-lane dynamics. Default `None`; only
    /// [`crate::SerialChain`] and the pointer forwardings return `Some`.
    fn as_serial_chain(&self) -> Option<&crate::SerialChain<N>> {
        None
    }
}

/// Sign with sgn(0) = 0 (unlike `f64::signum`, which gives +-1 at +-0); NaN stays NaN.
#[inline(always)]
pub fn sgn(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        x * 0.0
    }
}

macro_rules! forward_robot_model {
    ($($ty:ty),*) => {$(
        impl<const N: usize, R: RobotModel<N> + ?Sized> RobotModel<N> for $ty {
            fn mass_matrix(&self, q: &Vector<N>) -> Matrix<N> { (**self).mass_matrix(q) }
            fn coriolis_matrix(&self, q: &Vector<N>, qd: &Vector<N>) -> Matrix<N> {
                (**self).coriolis_matrix(q, qd)
            }
            fn coriolis_times_qd(&self, q: &Vector<N>, qd: &Vector<N>) -> Vector<N> {
                (**self).coriolis_times_qd(q, qd)
            }
            fn gravity(&self, q: &Vector<N>) -> Vector<N> { (**self).gravity(q) }
            fn viscous(&self) -> Vector<N> { (**self).viscous() }
            fn coulomb(&self) -> Vector<N> { (**self).coulomb() }
            fn friction(&self, qd: &Vector<N>) -> Vector<N> { (**self).friction(qd) }
            fn feedforward(&self, q: &Vector<N>, qd: &Vector<N>, qdd: &Vector<N>) -> Vector<N> {
                (**self).feedforward(q, qd, qdd)
            }
            fn forward_dynamics(&self, q: &Vector<N>, qd: &Vector<N>, tau: &Vector<N>) -> Vector<N> {
                (**self).forward_dynamics(q, qd, tau)
            }
            #[inline(always)]
            fn as_two_link(&self) -> Option<&TwoLinkArm> { (**self).as_two_link() }
            #[inline(always)]
            fn as_serial_chain(&self) -> Option<&crate::SerialChain<N>> { (**self).as_serial_chain() }
        }
    )*};
}
forward_robot_model!(Box<R>, &R, std::sync::Arc<R>);

/// Physical parameters of the planar 2-DOF arm of docs/model.md §1.1 (q = 0 hangs straight down).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TwoLinkParams {
    /// Length of link 1, m.
    pub l1: f64,
    /// Length of link 2, m (not in the dynamics; kept for kinematics and documents).
    pub l2: f64,
    /// Distance from joint 1 to the centre of mass of link 1, m.
    pub lc1: f64,
    /// Distance from joint 2 to the centre of mass of link 2, m (docs/decisions.md §10.1: 0.048).
    pub lc2: f64,
    /// Mass of link 1, kg.
    pub m1: f64,
    /// Mass of link 2, kg.
    pub m2: f64,
    /// Inertia of link 1 about its centre of mass, kg m^2.
    pub i1: f64,
    /// Inertia of link 2 about its centre of mass, kg m^2.
    pub i2: f64,
    /// Gravitational acceleration, m/s^2.
    pub g: f64,
    /// Viscous friction coefficients, N m s/rad.
    pub fv: [f64; 2],
    /// Coulomb friction coefficients, N m (zeros = off).
    pub fc: [f64; 2],
}

impl TwoLinkParams {
    /// The paper's CICESE arm (docs/model.md §1.1, lc2 = 0.048 and Fc = (7.17, 1.734) per docs/decisions.md
    /// Decisions), Coulomb friction on.
    pub fn paper() -> Self {
        TwoLinkParams {
            l1: 0.45,
            l2: 0.45,
            lc1: 0.091,
            lc2: 0.048,
            m1: 23.902,
            m2: 3.880,
            i1: 1.266,
            i2: 0.093,
            g: 9.81,
            fv: [2.288, 0.175],
            fc: [7.17, 1.734],
        }
    }

    /// The same parameters with Coulomb friction switched off (fc = 0).
    pub fn without_coulomb(mut self) -> Self {
        self.fc = [0.0, 0.0];
        self
    }
}

/// The paper's 2-DOF arm (docs/model.md §1.1) in closed form, with the parameter products precomputed.
///
/// `M11 = a + 2 b cos q2`, `M12 = d + b cos q2`, `M22 = d`, `h = b sin q2`, with
/// `a = m1 lc1^2 + m2 (l1^2 + lc2^2) + I1 + I2`, `b = m2 l1 lc2`, `d = m2 lc2^2 + I2`;
/// `C = [[-h q2', -h (q1' + q2')], [+h q1', 0]]` (docs/decisions.md §10.2: +);
/// `g1 = g_a sin q1 + g_b sin(q1 + q2)`, `g2 = g_b sin(q1 + q2)`, `g_a = (m1 lc1 + m2 l1) g`,
/// `g_b = m2 lc2 g`.
#[derive(Clone, Debug, PartialEq)]
pub struct TwoLinkArm {
    params: TwoLinkParams,
    a: f64,
    b: f64,
    d: f64,
    ga: f64,
    gb: f64,
    fv: Vector<2>,
    fc: Vector<2>,
}

impl TwoLinkArm {
    /// Builds the arm and precomputes the parameter products (no validation: documents
    /// validate their parameters; a non-physical arm simply simulates non-physically).
    pub fn new(p: TwoLinkParams) -> Self {
        TwoLinkArm {
            a: p.m1 * p.lc1 * p.lc1 + p.m2 * (p.l1 * p.l1 + p.lc2 * p.lc2) + p.i1 + p.i2,
            b: p.m2 * p.l1 * p.lc2,
            d: p.m2 * p.lc2 * p.lc2 + p.i2,
            ga: (p.m1 * p.lc1 + p.m2 * p.l1) * p.g,
            gb: p.m2 * p.lc2 * p.g,
            fv: Vector::<2>::new(p.fv[0], p.fv[1]),
            fc: Vector::<2>::new(p.fc[0], p.fc[1]),
            params: p,
        }
    }

    /// The parameters the arm was built from.
    pub fn params(&self) -> &TwoLinkParams {
        &self.params
    }

    /// Potential energy U(q), J, zero with both links hanging down; `g(q) = dU/dq`.
    pub fn potential_energy(&self, q: &Vector<2>) -> f64 {
        self.ga * (1.0 - q[0].cos()) + self.gb * (1.0 - (q[0] + q[1]).cos())
    }
}

impl RobotModel<2> for TwoLinkArm {
    #[inline]
    fn mass_matrix(&self, q: &Vector<2>) -> Matrix<2> {
        let c2 = q[1].cos();
        let m12 = self.d + self.b * c2;
        Matrix::<2>::new(self.a + 2.0 * self.b * c2, m12, m12, self.d)
    }

    #[inline]
    fn coriolis_matrix(&self, q: &Vector<2>, qd: &Vector<2>) -> Matrix<2> {
        let h = self.b * q[1].sin();
        Matrix::<2>::new(-h * qd[1], -h * (qd[0] + qd[1]), h * qd[0], 0.0)
    }

    #[inline]
    fn coriolis_times_qd(&self, q: &Vector<2>, qd: &Vector<2>) -> Vector<2> {
        let h = self.b * q[1].sin();
        Vector::<2>::new(-h * qd[1] * (2.0 * qd[0] + qd[1]), h * qd[0] * qd[0])
    }

    #[inline]
    fn gravity(&self, q: &Vector<2>) -> Vector<2> {
        let s12 = (q[0] + q[1]).sin();
        Vector::<2>::new(self.ga * q[0].sin() + self.gb * s12, self.gb * s12)
    }

    #[inline]
    fn viscous(&self) -> Vector<2> {
        self.fv
    }

    #[inline]
    fn coulomb(&self) -> Vector<2> {
        self.fc
    }

    #[inline]
    fn friction(&self, qd: &Vector<2>) -> Vector<2> {
        Vector::<2>::new(
            self.fv[0] * qd[0] + self.fc[0] * sgn(qd[0]),
            self.fv[1] * qd[1] + self.fc[1] * sgn(qd[1]),
        )
    }

    #[inline]
    fn feedforward(&self, q: &Vector<2>, qd: &Vector<2>, qdd: &Vector<2>) -> Vector<2> {
        let (s1, c1) = sin_cos(q[0]);
        let (s2, c2) = sin_cos(q[1]);
        let s12 = s1 * c2 + c1 * s2;
        let h = self.b * s2;
        let m11 = self.a + 2.0 * self.b * c2;
        let m12 = self.d + self.b * c2;
        Vector::<2>::new(
            m11 * qdd[0] + m12 * qdd[1] - h * qd[1] * (2.0 * qd[0] + qd[1])
                + self.ga * s1
                + self.gb * s12
                + self.fv[0] * qd[0],
            m12 * qdd[0] + self.d * qdd[1] + h * qd[0] * qd[0] + self.gb * s12 + self.fv[1] * qd[1],
        )
    }

    /// Closed-form 2x2 solve; one `sin_cos` per joint angle, sin(q1 + q2) by the angle sum.
    #[inline(always)]
    fn forward_dynamics(&self, q: &Vector<2>, qd: &Vector<2>, tau: &Vector<2>) -> Vector<2> {
        let a = self.accel([q[0], q[1]], [qd[0], qd[1]], [tau[0], tau[1]]);
        Vector::<2>::new(a[0], a[1])
    }

    #[inline(always)]
    fn as_two_link(&self) -> Option<&TwoLinkArm> {
        Some(self)
    }
}

impl TwoLinkArm {
    /// Forward dynamics (1) on plain arrays (the simulator's hot path): q'' in rad/s^2 for
    /// q (rad), q' (rad/s), tau (N m). One `sin_cos` per joint angle (both angles' kernels
    /// lane-wise), then [`TwoLinkArm::accel_sc`].
    #[inline(always)]
    pub fn accel(&self, q: [f64; 2], qd: [f64; 2], tau: [f64; 2]) -> [f64; 2] {
        self.accel_sc(sin_cos2(q), qd, tau)
    }

    /// [`TwoLinkArm::accel`] given `([sin q1, sin q2], [cos q1, cos q2])`: sin(q1 + q2) by
    /// the angle sum, the Coulomb term as a signed constant (sgn(0) = 0), and the
    /// closed-form 2x2 solve with the determinant `M11 M22 - M12^2`.
    #[inline(always)]
    pub fn accel_sc(
        &self,
        ([s1, s2], [c1, c2]): ([f64; 2], [f64; 2]),
        qd: [f64; 2],
        tau: [f64; 2],
    ) -> [f64; 2] {
        let v = lanes::Portable::<1>;
        let one = |x: [f64; 2]| [lanes::Lanes([x[0]]), lanes::Lanes([x[1]])];
        let a = self.accel_v(v, (one([s1, s2]), one([c1, c2])), one(qd), one(tau));
        [a[0].0[0], a[1].0[0]]
    }
}

impl TwoLinkArm {
    /// [`TwoLinkArm::accel_sc`] in K lanes of any instruction set ([`lanes`]; the scalar
    /// function is its one-lane [`lanes::Portable`] case): sines `s`, cosines `c`,
    /// velocities `qd` (rad/s) and torques `tau` (N m) per joint; returns q'' (rad/s^2) per
    /// joint. This arm in every lane ([`ArmV::splat`]).
    #[inline(always)]
    pub fn accel_v<T: Isa<K>, const K: usize>(
        &self,
        v: T,
        sc: ([T::V; 2], [T::V; 2]),
        qd: [T::V; 2],
        tau: [T::V; 2],
    ) -> [T::V; 2] {
        ArmV::splat(v, self).accel(v, sc, qd, tau)
    }
}

/// The parameter products of K 2-DOF arms, one per lane (plant variants in lockstep,
/// docs/rig.md §9.6), or of one arm in every lane: the model (1) of [`TwoLinkArm`] with
/// the products a, b, 2b, d, g a', g b' and the friction coefficients as vectors.
#[derive(Clone, Copy, Debug)]
pub struct ArmV<V> {
    a: V,
    b: V,
    b2: V,
    d: V,
    ga: V,
    gb: V,
    fv: [V; 2],
    fc: [V; 2],
}

impl<V: Copy> ArmV<V> {
    /// `arm` in every lane.
    #[inline(always)]
    pub fn splat<T: Isa<K, V = V>, const K: usize>(v: T, arm: &TwoLinkArm) -> Self {
        ArmV {
            a: v.splat(arm.a),
            b: v.splat(arm.b),
            // `2 b` in scalar arithmetic (exact), as `TwoLinkArm::mass_matrix` forms it.
            b2: v.splat(2.0 * arm.b),
            d: v.splat(arm.d),
            ga: v.splat(arm.ga),
            gb: v.splat(arm.gb),
            fv: [v.splat(arm.fv[0]), v.splat(arm.fv[1])],
            fc: [v.splat(arm.fc[0]), v.splat(arm.fc[1])],
        }
    }

    /// `arms[l]` in lane l.
    #[inline(always)]
    pub fn of<T: Isa<K, V = V>, const K: usize>(v: T, arms: &[&TwoLinkArm; K]) -> Self {
        let rows: [[f64; 10]; K] = std::array::from_fn(|l| {
            let m = arms[l];
            let (fv, fc) = (m.fv, m.fc);
            [
                m.a,
                m.b,
                2.0 * m.b,
                m.d,
                m.ga,
                m.gb,
                fv[0],
                fv[1],
                fc[0],
                fc[1],
            ]
        });
        let [a, b, b2, d, ga, gb, fv0, fv1, fc0, fc1] = v.columns_of(&rows);
        ArmV {
            a,
            b,
            b2,
            d,
            ga,
            gb,
            fv: [fv0, fv1],
            fc: [fc0, fc1],
        }
    }

    /// Forward dynamics (1) in every lane: sines `s`, cosines `c`, velocities `qd` (rad/s)
    /// and torques `tau` (N m) per joint; returns q'' (rad/s^2) per joint. sin(q1 + q2) by
    /// the angle sum, the Coulomb term as a signed constant (sgn(0) = 0), and the
    /// closed-form 2x2 solve with the determinant `M11 M22 - M12^2`.
    #[inline(always)]
    pub fn accel<T: Isa<K, V = V>, const K: usize>(
        &self,
        v: T,
        (s, c): ([V; 2], [V; 2]),
        qd: [V; 2],
        tau: [V; 2],
    ) -> [V; 2]
    where
        V: Vf64<K>,
    {
        let (s1, s2, c2) = (s[0], s[1], c[1]);
        let (v1, v2) = (qd[0], qd[1]);
        let s12 = s1.mul(c2).add(c[0].mul(s2));
        let h = self.b.mul(s2);
        let gb12 = self.gb.mul(s12);
        let r1 = tau[0]
            .add(h.mul(v2).mul(v.splat(2.0).mul(v1).add(v2)))
            .sub(self.ga.mul(s1))
            .sub(gb12)
            .sub(self.fv[0].mul(v1))
            .sub(coulomb_v(v, self.fc[0], v1));
        let r2 = tau[1]
            .sub(h.mul(v1).mul(v1))
            .sub(gb12)
            .sub(self.fv[1].mul(v2))
            .sub(coulomb_v(v, self.fc[1], v2));
        let m11 = self.a.add(self.b2.mul(c2));
        let m12 = self.d.add(self.b.mul(c2));
        let m22 = self.d;
        let inv_det = v.splat(1.0).div(m11.mul(m22).sub(m12.mul(m12)));
        [
            m22.mul(r1).sub(m12.mul(r2)).mul(inv_det),
            m11.mul(r2).sub(m12.mul(r1)).mul(inv_det),
        ]
    }
}

/// [`coulomb_term`] in K lanes (`fc` per lane).
#[inline(always)]
fn coulomb_v<T: Isa<K>, const K: usize>(v: T, fc: T::V, vel: T::V) -> T::V {
    let zero = v.splat(0.0);
    v.select(vel.eq(zero), zero, fc.copysign(vel))
}

/// `fc * sgn(v)` without branches: fc with the sign of v, 0 for v = +-0. (A NaN v gives
/// +-fc here, not NaN; the viscous term `fv v` carries the NaN into the sum anyway.)
#[inline(always)]
pub fn coulomb_term(fc: f64, v: f64) -> f64 {
    let f = fc.copysign(v);
    if v == 0.0 {
        0.0
    } else {
        f
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn arm() -> TwoLinkArm {
        TwoLinkArm::new(TwoLinkParams::paper())
    }

    fn rand_vec(rng: &mut ChaCha8Rng, r: f64) -> Vector<2> {
        Vector::<2>::new(rng.gen_range(-r..r), rng.gen_range(-r..r))
    }

    /// M' by central differences along q' (M depends on q only).
    fn m_dot(arm: &TwoLinkArm, q: &Vector<2>, qd: &Vector<2>) -> Matrix<2> {
        let eps = 1e-6;
        (arm.mass_matrix(&(q + qd * eps)) - arm.mass_matrix(&(q - qd * eps))) / (2.0 * eps)
    }

    #[test]
    fn m_dot_minus_2c_is_skew_and_m_dot_is_c_plus_ct() {
        let arm = arm();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for _ in 0..200 {
            let q = rand_vec(&mut rng, 4.0);
            let qd = rand_vec(&mut rng, 5.0);
            let md = m_dot(&arm, &q, &qd);
            let c = arm.coriolis_matrix(&q, &qd);
            let n = md - 2.0 * c;
            assert!(
                (n + n.transpose()).amax() < 1e-8,
                "M'-2C not skew at {q:?} {qd:?}"
            );
            assert!((md - c - c.transpose()).amax() < 1e-8);
            assert!((c * qd - arm.coriolis_times_qd(&q, &qd)).amax() < 1e-12);
        }
    }

    #[test]
    fn paper_c21_sign_would_break_skew_symmetry() {
        // The printed C21 = -h q1' (docs/decisions.md §10.2) fails (5): guard the test's power.
        let arm = arm();
        let q = Vector::<2>::new(0.3, 0.9);
        let qd = Vector::<2>::new(1.1, -0.4);
        let mut c = arm.coriolis_matrix(&q, &qd);
        c[(1, 0)] = -c[(1, 0)];
        let n = m_dot(&arm, &q, &qd) - 2.0 * c;
        assert!((n + n.transpose()).amax() > 1e-2);
    }

    #[test]
    fn kinetic_energy_matches_link_kinematics() {
        // Independent derivation: T from the centre-of-mass velocities of both links.
        let arm = arm();
        let p = arm.params().clone();
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        for _ in 0..100 {
            let q = rand_vec(&mut rng, 4.0);
            let qd = rand_vec(&mut rng, 5.0);
            let (q1, q2) = (q[0], q[1]);
            let v1 = [p.lc1 * q1.cos() * qd[0], p.lc1 * q1.sin() * qd[0]];
            let w12 = qd[0] + qd[1];
            let v2 = [
                p.l1 * q1.cos() * qd[0] + p.lc2 * (q1 + q2).cos() * w12,
                p.l1 * q1.sin() * qd[0] + p.lc2 * (q1 + q2).sin() * w12,
            ];
            let t = 0.5 * p.m1 * (v1[0] * v1[0] + v1[1] * v1[1])
                + 0.5 * p.i1 * qd[0] * qd[0]
                + 0.5 * p.m2 * (v2[0] * v2[0] + v2[1] * v2[1])
                + 0.5 * p.i2 * w12 * w12;
            let tm = 0.5 * (qd.transpose() * arm.mass_matrix(&q) * qd)[(0, 0)];
            assert!((t - tm).abs() < 1e-12 * t.max(1.0), "{t} vs {tm}");
            // Gravity is the gradient of the potential of the centres of mass (y up).
            let u = |q: &Vector<2>| {
                p.m1 * p.g * (-p.lc1 * q[0].cos())
                    + p.m2 * p.g * (-p.l1 * q[0].cos() - p.lc2 * (q[0] + q[1]).cos())
            };
            let e = 1e-6;
            for i in 0..2 {
                let mut qp = q;
                let mut qm = q;
                qp[i] += e;
                qm[i] -= e;
                let gi = (u(&qp) - u(&qm)) / (2.0 * e);
                assert!((gi - arm.gravity(&q)[i]).abs() < 1e-7);
            }
        }
    }

    #[test]
    fn forward_dynamics_inverts_the_equation_of_motion() {
        let arm = arm();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..200 {
            let q = rand_vec(&mut rng, 6.0);
            let qd = rand_vec(&mut rng, 5.0);
            let tau = rand_vec(&mut rng, 100.0);
            let qdd = arm.forward_dynamics(&q, &qd, &tau);
            let back = arm.mass_matrix(&q) * qdd
                + arm.coriolis_matrix(&q, &qd) * qd
                + arm.gravity(&q)
                + arm.friction(&qd);
            assert!((back - tau).amax() < 1e-10, "{back:?} vs {tau:?}");
            // The generic (Cholesky) default path agrees with the closed form.
            let boxed: Box<dyn RobotModel<2>> = Box::new(arm.clone());
            let generic = GenericArm(&arm).forward_dynamics(&q, &qd, &tau);
            assert!((generic - qdd).amax() < 1e-9);
            let ff = boxed.feedforward(&q, &qd, &qdd);
            let ff_ref = arm.mass_matrix(&q) * qdd
                + arm.coriolis_times_qd(&q, &qd)
                + arm.gravity(&q)
                + arm.viscous().component_mul(&qd);
            assert!((ff - ff_ref).amax() < 1e-10);
        }
    }

    /// The arm seen only through the required trait methods (default provided methods).
    struct GenericArm<'a>(&'a TwoLinkArm);
    impl RobotModel<2> for GenericArm<'_> {
        fn mass_matrix(&self, q: &Vector<2>) -> Matrix<2> {
            self.0.mass_matrix(q)
        }
        fn coriolis_matrix(&self, q: &Vector<2>, qd: &Vector<2>) -> Matrix<2> {
            self.0.coriolis_matrix(q, qd)
        }
        fn coriolis_times_qd(&self, q: &Vector<2>, qd: &Vector<2>) -> Vector<2> {
            self.0.coriolis_matrix(q, qd) * qd
        }
        fn gravity(&self, q: &Vector<2>) -> Vector<2> {
            self.0.gravity(q)
        }
        fn viscous(&self) -> Vector<2> {
            self.0.viscous()
        }
        fn coulomb(&self) -> Vector<2> {
            self.0.coulomb()
        }
    }

    #[test]
    fn sgn_is_zero_at_zero() {
        assert_eq!(sgn(0.0), 0.0);
        assert_eq!(sgn(-0.0), 0.0);
        assert_eq!(sgn(3.0), 1.0);
        assert_eq!(sgn(-1e-300), -1.0);
        let arm = arm();
        assert_eq!(arm.friction(&Vector::<2>::zeros()), Vector::<2>::zeros());
        let f = arm.friction(&Vector::<2>::new(1.0, -2.0));
        assert!((f[0] - (2.288 + 7.17)).abs() < 1e-12);
        assert!((f[1] - (-0.35 - 1.734)).abs() < 1e-12);
    }
}
