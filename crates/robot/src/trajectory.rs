//! Desired joint trajectories with analytic derivatives: the exp-sine reference (111)-(112).

use crate::Vector;
use serde::{Deserialize, Serialize};

/// Desired position, velocity and acceleration at one time (rad, rad/s, rad/s^2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrajPoint<const N: usize> {
    /// Desired joint angles qd(t), rad.
    pub q: Vector<N>,
    /// Desired joint velocities qd'(t), rad/s.
    pub qd: Vector<N>,
    /// Desired joint accelerations qd''(t), rad/s^2.
    pub qdd: Vector<N>,
}

/// A desired trajectory in joint space, with analytic derivatives (docs/trajectory.md §2).
pub trait Trajectory<const N: usize>: Send + Sync {
    /// qd, qd', qd'' at time `t` (s).
    fn eval(&self, t: f64) -> TrajPoint<N>;
}

impl<const N: usize, T: Trajectory<N> + ?Sized> Trajectory<N> for Box<T> {
    fn eval(&self, t: f64) -> TrajPoint<N> {
        (**self).eval(t)
    }
}

impl<const N: usize, T: Trajectory<N> + ?Sized> Trajectory<N> for &T {
    fn eval(&self, t: f64) -> TrajPoint<N> {
        (**self).eval(t)
    }
}

/// One joint of (111)-(112): `qd(t) = a + b (1 - e^{-d t^3}) + c (1 - e^{-d t^3}) sin(w t)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExpSineJoint {
    /// Offset, rad.
    pub a: f64,
    /// Step amplitude, rad.
    pub b: f64,
    /// Sine amplitude, rad.
    pub c: f64,
    /// Rate of the exponential envelope, 1/s^3.
    pub d: f64,
    /// Sine frequency, rad/s.
    pub w: f64,
}

impl ExpSineJoint {
    /// `[q, q', q'', q''']` at `t` (rad, rad/s, rad/s^2, rad/s^3), in closed form.
    ///
    /// With `u = 1 - E`, `E = e^{-d t^3}`: `u' = 3 d t^2 E`, `u'' = (6 d t - 9 d^2 t^4) E`,
    /// `u''' = (6 d - 54 d^2 t^3 + 27 d^3 t^6) E`; with `v = b + c sin(w t)`, q = a + u v and
    /// the Leibniz rule gives the derivatives.
    pub fn derivatives(&self, t: f64) -> [f64; 4] {
        let ExpSineJoint { a, b, c, d, w } = *self;
        let t2 = t * t;
        let t3 = t2 * t;
        let e = (-d * t3).exp();
        let u = 1.0 - e;
        let u1 = 3.0 * d * t2 * e;
        let u2 = (6.0 * d * t - 9.0 * d * d * t3 * t) * e;
        let u3 = (6.0 * d - 54.0 * d * d * t3 + 27.0 * d * d * d * t3 * t3) * e;
        let (s, co) = (w * t).sin_cos();
        let v = b + c * s;
        let v1 = c * w * co;
        let v2 = -c * w * w * s;
        let v3 = -c * w * w * w * co;
        [
            a + u * v,
            u1 * v + u * v1,
            u2 * v + 2.0 * u1 * v1 + u * v2,
            u3 * v + 3.0 * u2 * v1 + 3.0 * u1 * v2 + u * v3,
        ]
    }
}

/// The exp-sine trajectory (111)-(112), one [`ExpSineJoint`] per joint.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExpSine<const N: usize> {
    /// Per-joint parameters.
    #[serde(with = "serde_arrays")]
    pub joints: [ExpSineJoint; N],
}

impl<const N: usize> ExpSine<N> {
    /// Third derivative qd'''(t), rad/s^3.
    pub fn jerk(&self, t: f64) -> Vector<N> {
        Vector::<N>::from_fn(|i, _| self.joints[i].derivatives(t)[3])
    }
}

impl ExpSine<2> {
    /// The paper's trajectory (docs/trajectory.md §2): a = pi/2 both; b = (pi/4, pi/3); c = (pi/18, 25 pi/36);
    /// d = (2.0, 1.8) 1/s^3; w = (15, 3.5) rad/s.
    pub fn paper() -> Self {
        use std::f64::consts::PI;
        ExpSine {
            joints: [
                ExpSineJoint {
                    a: PI / 2.0,
                    b: PI / 4.0,
                    c: PI / 18.0,
                    d: 2.0,
                    w: 15.0,
                },
                ExpSineJoint {
                    a: PI / 2.0,
                    b: PI / 3.0,
                    c: 25.0 * PI / 36.0,
                    d: 1.8,
                    w: 3.5,
                },
            ],
        }
    }
}

impl<const N: usize> TrajPoint<N> {
    /// The point whose joint i has `[q, q', q'', jerk] = derivatives(i)` (rad, rad/s,
    /// rad/s^2; the jerk is dropped).
    #[inline]
    pub fn from_joints(derivatives: impl Fn(usize) -> [f64; 4]) -> Self {
        let mut p = TrajPoint {
            q: Vector::<N>::zeros(),
            qd: Vector::<N>::zeros(),
            qdd: Vector::<N>::zeros(),
        };
        for i in 0..N {
            let [q, qd, qdd, _] = derivatives(i);
            p.q[i] = q;
            p.qd[i] = qd;
            p.qdd[i] = qdd;
        }
        p
    }
}

impl<const N: usize> Trajectory<N> for ExpSine<N> {
    fn eval(&self, t: f64) -> TrajPoint<N> {
        TrajPoint::from_joints(|i| self.joints[i].derivatives(t))
    }
}

/// Serde for `[T; N]` with a const `N` (serde's derive only covers N <= 32 without this, and
/// not generic N at all).
mod serde_arrays {
    use serde::de::Error;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer, T: Serialize, const N: usize>(
        v: &[T; N],
        s: S,
    ) -> Result<S::Ok, S::Error> {
        v.as_slice().serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>, T: Deserialize<'de>, const N: usize>(
        d: D,
    ) -> Result<[T; N], D::Error> {
        let v = Vec::<T>::deserialize(d)?;
        let len = v.len();
        v.try_into()
            .map_err(|_| D::Error::invalid_length(len, &format!("{N} joints").as_str()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_match_central_differences() {
        let traj = ExpSine::paper();
        let h = 1e-5;
        for j in &traj.joints {
            for k in 0..=200 {
                let t = 0.05 * f64::from(k);
                let d = j.derivatives(t);
                let p = j.derivatives(t + h);
                let m = j.derivatives(t - h);
                for n in 0..3 {
                    let fd = (p[n] - m[n]) / (2.0 * h);
                    let tol = 1e-6 * (1.0 + d[n + 1].abs());
                    assert!(
                        (fd - d[n + 1]).abs() < tol,
                        "order {} at t={t}: {fd} vs {}",
                        n + 1,
                        d[n + 1]
                    );
                }
                // Second difference of the position against q'' (independent of q').
                let fd2 = (p[0] - 2.0 * d[0] + m[0]) / (h * h);
                assert!((fd2 - d[2]).abs() < 1e-3 * (1.0 + d[2].abs()));
            }
        }
    }

    #[test]
    fn known_values() {
        // Hand values: qd(0) = a; the envelope vanishes with all derivatives up to 2 at 0;
        // u''' (0) = 6 d, so q'''(0) = 6 d b (sin 0 = 0).
        let traj = ExpSine::paper();
        let j = traj.joints[0];
        let d0 = j.derivatives(0.0);
        assert_eq!(d0[0], std::f64::consts::FRAC_PI_2);
        assert_eq!((d0[1], d0[2]), (0.0, 0.0));
        assert!((d0[3] - 6.0 * 2.0 * std::f64::consts::FRAC_PI_4).abs() < 1e-12);
        // For large t the envelope is 1: q = a + b + c sin(wt).
        let t = 9.0;
        let q = traj.eval(t).q[1];
        let j2 = traj.joints[1];
        assert!((q - (j2.a + j2.b + j2.c * (j2.w * t).sin())).abs() < 1e-12);
        assert!((traj.jerk(t)[1] - (-j2.c * j2.w.powi(3) * (j2.w * t).cos())).abs() < 1e-9);
    }

    #[test]
    fn serde_round_trip() {
        let traj = ExpSine::paper();
        let s = serde_json::to_string(&traj).unwrap();
        let back: ExpSine<2> = serde_json::from_str(&s).unwrap();
        assert_eq!(back, traj);
        assert!(serde_json::from_str::<ExpSine<3>>(&s).is_err());
    }
}
