//! The simulation loop with a rig between the sampled control law and the arm
//! (docs/rig.md §9.3): measure, estimate, compute, quantise, delay, amplify, lag, saturate.

use std::collections::VecDeque;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use super::{clip, invalid, Fixed, IntegratorKind, SimError, SimPlan, SATURATION_TOLERANCE};
use crate::integrator::{dp5_step, rk4_step, OdeState, State};
use crate::rig::{dac, Friction, PositionSource, Rig, VelocityEstimator, VelocityState};
use crate::tableau::{DP5, RK4};
use crate::Controller;
use robot::{RobotModel, Vector};

/// A validated rig with what the loop precomputes from it.
#[derive(Clone, Debug)]
pub(crate) struct RigPlan<const N: usize> {
    pub(crate) rig: Rig<N>,
    /// The command computed at step k is applied from step k + delay_steps.
    delay_steps: usize,
    /// `exp(-c_i h / T_j)` of stage i (c_i the tableau's node) and joint j; 0 without lag.
    decay: [[f64; N]; 8],
    /// `exp(-h / T_j)`: the lag over a whole step; 0 without lag.
    decay_step: [f64; N],
}

/// The friction laws of `rig`, if it has any.
pub(super) fn friction_of<const N: usize>(rig: &Rig<N>) -> Option<[Option<Friction>; N]> {
    rig.joints
        .iter()
        .any(|j| j.friction.is_some())
        .then(|| std::array::from_fn(|i| rig.joints[i].friction))
}

fn check(ok: bool, field: &'static str, joint: usize, message: String) -> Result<(), SimError> {
    if ok {
        Ok(())
    } else {
        Err(invalid(field, format!("joint {}: {message}", joint + 1)))
    }
}

fn validate_joints<const N: usize>(rig: &Rig<N>, limits: &Vector<N>) -> Result<(), SimError> {
    for (i, j) in rig.joints.iter().enumerate() {
        if let Some(e) = j.encoder {
            check(
                e.counts_per_rev >= 1,
                "rig.encoder.counts_per_rev",
                i,
                "must be at least 1".into(),
            )?;
        }
        check(
            j.offset_rad.is_finite(),
            "rig.offset_rad",
            i,
            format!("must be finite, got {}", j.offset_rad),
        )?;
        check(
            j.noise_std_rad.is_finite() && j.noise_std_rad >= 0.0,
            "rig.noise_std_rad",
            i,
            format!("must be finite and >= 0 rad, got {}", j.noise_std_rad),
        )?;
        if let VelocityEstimator::FilteredDifference { cutoff_rad_s } = j.velocity {
            check(
                cutoff_rad_s.is_finite() && cutoff_rad_s > 0.0,
                "rig.velocity.cutoff_rad_s",
                i,
                format!("must be finite and > 0 rad/s, got {cutoff_rad_s}"),
            )?;
        }
        if let Some(b) = j.dac_bits {
            check(
                (1..=52).contains(&b),
                "rig.dac_bits",
                i,
                format!("must be in 1..=52, got {b}"),
            )?;
            check(
                limits[i].is_finite(),
                "rig.dac_bits",
                i,
                "a D/A converter needs a finite torque limit to span".into(),
            )?;
        }
        check(
            j.amplifier_gain.is_finite() && j.amplifier_gain > 0.0,
            "rig.amplifier_gain",
            i,
            format!("must be finite and > 0, got {}", j.amplifier_gain),
        )?;
        check(
            j.lag_time_constant_s.is_finite() && j.lag_time_constant_s >= 0.0,
            "rig.lag_time_constant_s",
            i,
            format!("must be finite and >= 0 s, got {}", j.lag_time_constant_s),
        )?;
        if let Some(f) = j.friction {
            for (name, v) in [
                ("rig.friction.coulomb_positive_nm", f.coulomb_positive_nm),
                ("rig.friction.coulomb_negative_nm", f.coulomb_negative_nm),
            ] {
                check(
                    v.is_finite() && v >= 0.0,
                    name,
                    i,
                    format!("must be finite and >= 0 N m, got {v}"),
                )?;
            }
            if let Some(s) = f.stribeck {
                check(
                    s.static_nm.is_finite() && s.static_nm >= 0.0,
                    "rig.friction.stribeck.static_nm",
                    i,
                    format!("must be finite and >= 0 N m, got {}", s.static_nm),
                )?;
                check(
                    s.velocity_rad_s.is_finite() && s.velocity_rad_s > 0.0,
                    "rig.friction.stribeck.velocity_rad_s",
                    i,
                    format!("must be finite and > 0 rad/s, got {}", s.velocity_rad_s),
                )?;
            }
            if let Some(v) = f.smooth_velocity_rad_s {
                check(
                    v.is_finite() && v > 0.0,
                    "rig.friction.smooth_velocity_rad_s",
                    i,
                    format!("must be finite and > 0 rad/s, got {v}"),
                )?;
            }
        }
    }
    Ok(())
}

impl<const N: usize> RigPlan<N> {
    /// Validates `rig` against `plan`; `None` when only friction laws remain (the plain
    /// loops then run, with the friction in the plant's slope).
    pub(super) fn new<P: RobotModel<N>>(
        plan: &SimPlan<P, N>,
        rig: Rig<N>,
    ) -> Result<Option<Self>, SimError> {
        let cfg = &plan.config;
        validate_joints(&rig, &cfg.torque_limits)?;
        if !(rig.delay_samples.is_finite() && rig.delay_samples >= 0.0) {
            return Err(invalid(
                "rig.delay_samples",
                format!("must be finite and >= 0 samples, got {}", rig.delay_samples),
            ));
        }
        let actuates = rig
            .joints
            .iter()
            .any(|j| j.dac_bits.is_some() || j.amplifier_gain != 1.0);
        if !(rig.needs_sampling() || actuates) {
            return Ok(None);
        }
        if plan.hold == 0 {
            return Err(invalid(
                "rig",
                "sensing, delay, D/A quantisation, amplifier gains and actuator lag need a \
                 sampled controller (simulation.controller_mode kind \"sampled\")"
                    .into(),
            ));
        }
        let c: &[f64] = match cfg.integrator {
            IntegratorKind::Dp5 => &DP5.c,
            IntegratorKind::Rk4 => &RK4.c,
            IntegratorKind::Dp45 { .. } => {
                return Err(invalid(
                    "rig",
                    "the rig needs a fixed-step integrator (dp5 or rk4)".into(),
                ))
            }
        };
        let steps = rig.delay_samples * plan.hold as f64;
        let delay_steps = steps.round();
        if (steps - delay_steps).abs() > 1e-9 * steps.max(1.0) {
            return Err(invalid(
                "rig.delay_samples",
                format!(
                    "{} samples of {} steps is not a whole number of integration steps \
                     ({steps}); make delay_samples x period a multiple of the step",
                    rig.delay_samples, plan.hold
                ),
            ));
        }
        let h = cfg.step;
        let lag = |c: f64, j: usize| {
            let t = rig.joints[j].lag_time_constant_s;
            if t == 0.0 {
                0.0
            } else {
                (-c * h / t).exp()
            }
        };
        let mut decay = [[0.0; N]; 8];
        for (i, ci) in c.iter().enumerate() {
            decay[i] = std::array::from_fn(|j| lag(*ci, j));
        }
        Ok(Some(RigPlan {
            delay_steps: delay_steps as usize,
            decay,
            decay_step: std::array::from_fn(|j| lag(1.0, j)),
            rig,
        }))
    }
}

impl<P: RobotModel<N>, const N: usize> SimPlan<P, N> {
    /// The loop with the rig; `observe(k, qd(t_k), y, tau(t_k), clipped)` as in the plain
    /// loop, with `y.q` the positions the metrics use ([`PositionSource`]).
    pub(super) fn simulate_rig<C, O>(
        &self,
        method: Fixed,
        c: &C,
        mut observe: O,
    ) -> Result<(), SimError>
    where
        C: Controller<N> + ?Sized,
        O: FnMut(usize, &Vector<N>, &State<N>, &Vector<N>, &[bool; N]),
    {
        let Some(rp) = &self.rig else {
            return Ok(());
        };
        let rig = &rp.rig;
        let h = self.config.step;
        let hold = self.hold.max(1);
        let ts = hold as f64 * h;
        let lim = self.config.torque_limits;
        let mut y = State {
            q: self.config.q0,
            v: self.config.qd0,
        };
        let mut vel: [VelocityState; N] = std::array::from_fn(|i| {
            VelocityState::new(&rig.joints[i].velocity, ts, self.config.qd0[i])
        });
        let mut rng = ChaCha8Rng::seed_from_u64(rig.noise_seed);
        // Commands in flight: (step from which it applies, command, clipped flags).
        let mut line: VecDeque<(usize, [f64; N], [bool; N])> =
            VecDeque::with_capacity(rp.delay_steps / hold + 2);
        // The actuator's input (after D/A and gain; zero until the first command arrives)
        // and its output at the start of the step.
        let mut applied = [0.0; N];
        let mut applied_sat = [false; N];
        let mut act = [0.0; N];
        for k in 0..=self.n_steps {
            let r0 = &self.refs[k * self.slots_per_step];
            let mut ym = [0.0; N];
            for (i, j) in rig.joints.iter().enumerate() {
                let mut x = y.q[i] - j.offset_rad;
                if j.noise_std_rad > 0.0 {
                    x += j.noise_std_rad * rng.sample::<f64, _>(StandardNormal);
                }
                ym[i] = match j.encoder {
                    Some(e) => e.read(x),
                    None => x,
                };
            }
            if k % hold == 0 {
                let mut e = Vector::<N>::zeros();
                let mut ed = Vector::<N>::zeros();
                for (i, j) in rig.joints.iter().enumerate() {
                    let v = match j.velocity {
                        VelocityEstimator::Exact => y.v[i],
                        _ => vel[i].update(k == 0, ym[i]),
                    };
                    e[i] = r0.q[i] - ym[i];
                    ed[i] = r0.v[i] - v;
                }
                let u = c.feedback(&e, &ed) + r0.ff;
                let mut cmd = [0.0; N];
                let mut sat = [false; N];
                for (i, j) in rig.joints.iter().enumerate() {
                    sat[i] = u[i].abs() > lim[i] * (1.0 + SATURATION_TOLERANCE);
                    let uq = match j.dac_bits {
                        Some(b) => dac(u[i], lim[i], b),
                        None => u[i],
                    };
                    cmd[i] = j.amplifier_gain * uq;
                }
                line.push_back((k + rp.delay_steps, cmd, sat));
            }
            while let Some(&(at, cmd, sat)) = line.front() {
                if at > k {
                    break;
                }
                applied = cmd;
                applied_sat = sat;
                line.pop_front();
            }
            let torque = |d: &[f64; N]| {
                Vector::<N>::from_fn(|j, _| clip(applied[j] + (act[j] - applied[j]) * d[j], lim[j]))
            };
            let tau = torque(&rp.decay[0]);
            let qm = match rig.metrics_from {
                PositionSource::Measured => Vector::<N>::from(ym),
                PositionSource::True => y.q,
            };
            observe(k, &r0.q, &State { q: qm, v: y.v }, &tau, &applied_sat);
            if k == self.n_steps {
                break;
            }
            let k1 = self.slope(&y, &tau);
            let mut f = |i: usize, yi: &State<N>| self.slope(yi, &torque(&rp.decay[i]));
            y = match method {
                Fixed::Dp5 => dp5_step(&self.dp5, &y, &k1, &mut f),
                Fixed::Rk4 => rk4_step(h, &y, k1, f),
            };
            act = std::array::from_fn(|j| applied[j] + (act[j] - applied[j]) * rp.decay_step[j]);
            if let Some(joint) = y.first_non_finite() {
                return Err(SimError::Diverged {
                    t: (k + 1) as f64 * h,
                    joint,
                });
            }
        }
        Ok(())
    }
}
