//! Quintic point-to-point trajectories: q0 -> qf over [t0, tf] with zero velocity and
//! acceleration at both ends, holding q0 before t0 and qf after tf.
//!
//! With `T = tf - t0`, `s = (t - t0) / T` and `D = qf - q0`, the minimum-jerk blend is
//! `q = q0 + D (10 s^3 - 15 s^4 + 6 s^5)`, so `q' = D (30 s^2 - 60 s^3 + 30 s^4) / T`,
//! `q'' = D (60 s - 180 s^2 + 120 s^3) / T^2` and `q''' = D (60 - 360 s + 360 s^2) / T^3`
//! (the jerk jumps at both ends; position, velocity and acceleration are continuous).

use crate::trajectory::{TrajPoint, Trajectory};
use crate::Vector;
use serde::{Deserialize, Serialize};

/// A bad argument of [`QuinticJoint::new`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum QuinticError {
    /// A position or time is NaN or infinite.
    #[error("{argument} = {value}: must be finite")]
    NonFinite {
        /// `"q0"`, `"qf"`, `"t0"` or `"tf"`.
        argument: &'static str,
        /// The value given.
        value: f64,
    },
    /// The move does not end after it starts.
    #[error("tf = {tf}: the move must end after it starts (tf > t0 = {t0})")]
    EmptyMove {
        /// Start time, s.
        t0: f64,
        /// End time, s.
        tf: f64,
    },
}

/// One joint's move: from `q0` (rad) at `t0` (s) to `qf` (rad) at `tf` (s), `tf > t0`.
/// [`QuinticJoint::new`] checks this; a struct literal with `tf <= t0` is a step from q0 to
/// qf at t0 (no blend), with NaN fields the derivatives are NaN.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct QuinticJoint {
    /// Start position, rad.
    pub q0: f64,
    /// Final position, rad.
    pub qf: f64,
    /// Start time of the move, s.
    pub t0: f64,
    /// End time of the move, s (> t0).
    pub tf: f64,
}

impl QuinticJoint {
    /// The move q0 -> qf over [t0, tf].
    ///
    /// # Errors
    /// [`QuinticError::NonFinite`] if an argument is NaN or infinite,
    /// [`QuinticError::EmptyMove`] if `tf <= t0`.
    pub fn new(q0: f64, qf: f64, t0: f64, tf: f64) -> Result<QuinticJoint, QuinticError> {
        for (argument, value) in [("q0", q0), ("qf", qf), ("t0", t0), ("tf", tf)] {
            if !value.is_finite() {
                return Err(QuinticError::NonFinite { argument, value });
            }
        }
        if tf <= t0 {
            return Err(QuinticError::EmptyMove { t0, tf });
        }
        Ok(QuinticJoint { q0, qf, t0, tf })
    }

    /// `[q, q', q'', q''']` at `t` (rad, rad/s, rad/s^2, rad/s^3), in closed form.
    pub fn derivatives(&self, t: f64) -> [f64; 4] {
        let QuinticJoint { q0, qf, t0, tf } = *self;
        if t <= t0 {
            return [q0, 0.0, 0.0, 0.0];
        }
        if t >= tf {
            return [qf, 0.0, 0.0, 0.0];
        }
        let big_t = tf - t0;
        let d = qf - q0;
        let s = (t - t0) / big_t;
        let s2 = s * s;
        let s3 = s2 * s;
        let pos = s3 * (10.0 + s * (-15.0 + 6.0 * s));
        let vel = s2 * (30.0 + s * (-60.0 + 30.0 * s));
        let acc = s * (60.0 + s * (-180.0 + 120.0 * s));
        let jerk = 60.0 + s * (-360.0 + 360.0 * s);
        [
            q0 + d * pos,
            d * vel / big_t,
            d * acc / (big_t * big_t),
            d * jerk / (big_t * big_t * big_t),
        ]
    }
}

/// `N` independent quintic moves (one per joint).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quintic<const N: usize> {
    /// Per-joint moves.
    pub joints: [QuinticJoint; N],
}

impl<const N: usize> Quintic<N> {
    /// Third derivative qd'''(t), rad/s^3 (zero outside the moves).
    pub fn jerk(&self, t: f64) -> Vector<N> {
        Vector::<N>::from_fn(|i, _| self.joints[i].derivatives(t)[3])
    }
}

impl<const N: usize> Trajectory<N> for Quintic<N> {
    fn eval(&self, t: f64) -> TrajPoint<N> {
        TrajPoint::from_joints(|i| self.joints[i].derivatives(t))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MOVE: QuinticJoint = QuinticJoint {
        q0: -0.4,
        qf: 1.1,
        t0: 0.5,
        tf: 2.5,
    };

    #[test]
    fn derivatives_match_central_differences() {
        let h = 1e-6;
        // Inside the move (away from the ends, where the jerk jumps).
        for k in 1..200 {
            let t = MOVE.t0 + (MOVE.tf - MOVE.t0) * f64::from(k) / 200.0;
            let d = MOVE.derivatives(t);
            let p = MOVE.derivatives(t + h);
            let m = MOVE.derivatives(t - h);
            for n in 0..3 {
                let fd = (p[n] - m[n]) / (2.0 * h);
                assert!(
                    (fd - d[n + 1]).abs() < 1e-6 * (1.0 + d[n + 1].abs()),
                    "order {} at t={t}: {fd} vs {}",
                    n + 1,
                    d[n + 1]
                );
            }
            let h2 = 1e-4;
            let fd2 = (MOVE.derivatives(t + h2)[0] - 2.0 * d[0] + MOVE.derivatives(t - h2)[0])
                / (h2 * h2);
            assert!((fd2 - d[2]).abs() < 1e-4 * (1.0 + d[2].abs()));
        }
    }

    #[test]
    fn boundary_conditions_and_hold() {
        // Ends: q0 / qf with zero velocity and acceleration, continuous across the ends.
        for (t, q) in [(MOVE.t0, MOVE.q0), (MOVE.tf, MOVE.qf)] {
            for e in [-1e-9, 0.0, 1e-9] {
                let d = MOVE.derivatives(t + e);
                assert!((d[0] - q).abs() < 1e-12, "{d:?}");
                assert!(d[1].abs() < 1e-12 && d[2].abs() < 1e-6, "{d:?}");
            }
        }
        assert_eq!(MOVE.derivatives(-3.0), [MOVE.q0, 0.0, 0.0, 0.0]);
        assert_eq!(MOVE.derivatives(9.0), [MOVE.qf, 0.0, 0.0, 0.0]);
        // Hand values at the midpoint s = 1/2: position halfway, peak velocity
        // 15/8 D/T, zero acceleration, jerk -30 D/T^3.
        let mid = MOVE.derivatives(1.5);
        let (d, t) = (1.5, 2.0);
        assert!((mid[0] - 0.35).abs() < 1e-12);
        assert!((mid[1] - 15.0 / 8.0 * d / t).abs() < 1e-12);
        assert!(mid[2].abs() < 1e-12);
        assert!((mid[3] + 30.0 * d / (t * t * t)).abs() < 1e-12);
    }

    #[test]
    fn velocity_integrates_to_the_displacement() {
        // Simpson's rule on q' over [t0, tf] recovers qf - q0 (a second derivation).
        let n = 2000;
        let h = (MOVE.tf - MOVE.t0) / f64::from(n);
        let mut s = 0.0;
        for k in 0..=n {
            let w = if k == 0 || k == n {
                1.0
            } else if k % 2 == 1 {
                4.0
            } else {
                2.0
            };
            s += w * MOVE.derivatives(MOVE.t0 + h * f64::from(k))[1];
        }
        assert!((s * h / 3.0 - (MOVE.qf - MOVE.q0)).abs() < 1e-10);
    }

    #[test]
    fn new_refuses_empty_moves_and_non_finite_values() {
        assert_eq!(QuinticJoint::new(-0.4, 1.1, 0.5, 2.5), Ok(MOVE));
        for (t0, tf) in [(1.0, 1.0), (2.0, 1.0), (0.0, -1e-12)] {
            let e = QuinticJoint::new(0.0, 1.0, t0, tf).unwrap_err();
            assert_eq!(e, QuinticError::EmptyMove { t0, tf });
            assert_eq!(
                e.to_string(),
                format!("tf = {tf}: the move must end after it starts (tf > t0 = {t0})")
            );
        }
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for (k, name) in ["q0", "qf", "t0", "tf"].into_iter().enumerate() {
                let mut a = [0.0, 1.0, 0.0, 1.0];
                a[k] = bad;
                let e = QuinticJoint::new(a[0], a[1], a[2], a[3]).unwrap_err();
                assert!(
                    matches!(e, QuinticError::NonFinite { argument, .. } if argument == name),
                    "{e:?}"
                );
                assert!(e.to_string().starts_with(&format!("{name} = ")), "{e}");
            }
        }
    }

    #[test]
    fn vector_form() {
        let tr = Quintic {
            joints: [
                MOVE,
                QuinticJoint {
                    q0: 0.0,
                    qf: -1.0,
                    t0: 0.0,
                    tf: 1.0,
                },
            ],
        };
        let p = tr.eval(1.5);
        assert!((p.q[0] - 0.35).abs() < 1e-12);
        assert_eq!(p.q[1], -1.0);
        assert_eq!(tr.jerk(1.5)[1], 0.0);
    }
}
