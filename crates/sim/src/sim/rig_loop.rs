//! The simulation loop with a rig between the sampled control law and the arm
//! (docs/rig.md §9.3): measure, estimate, compute, quantise, delay, amplify, lag, saturate.
//!
//! [`SimPlan::simulate_rig`] is the loop for any arm ([`State`], the plant's forward
//! dynamics). For the closed-form 2-DOF arm with DP5 and no friction law,
//! `simulate_rig_two_link` runs the same operations on `[q1, q2, q1', q2']` arrays with the
//! stage sines and cosines rotated from the step's start, as the continuous fast path does;
//! its per-sample rig work is [`RigLanes`] with one lane, the very code the lockstep batch
//! (`crate::batch`) runs for K lanes, so that the batch is bitwise equal to it.

use std::collections::VecDeque;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use super::{
    check_finite, check_finite2, clip, invalid, state2, Fixed, IntegratorKind, Observe, Reference,
    SimError, SimPlan,
};
use crate::integrator::{dp5_step, rk4_step, Slopes, State};
use crate::rig::{dac, Friction, PositionSource, Rig, VelocityEstimator, VelocityState};
use crate::tableau::{DP5, RK4};
use crate::Controller;
use robot::fastmath::{sin_cos2, sin_cos2_near};
use robot::model::TwoLinkArm;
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

impl<const N: usize> RigPlan<N> {
    /// `exp(-c_i h / T_j)` of stage i (c_i the tableau's node) and joint j; 0 without lag:
    /// the stage torque is `clip(applied + (act - applied) * decay[i][j])`.
    pub(crate) fn decay(&self) -> &[[f64; N]; 8] {
        &self.decay
    }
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

/// [`check`] that `v` is finite and above zero (`strict`) or at least zero, in `unit`
/// (with its leading space, or empty).
fn check_sign(
    v: f64,
    strict: bool,
    field: &'static str,
    joint: usize,
    unit: &str,
) -> Result<(), SimError> {
    let (ok, op) = if strict {
        (v > 0.0, ">")
    } else {
        (v >= 0.0, ">=")
    };
    check(
        v.is_finite() && ok,
        field,
        joint,
        format!("must be finite and {op} 0{unit}, got {v}"),
    )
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
        check_sign(j.noise_std_rad, false, "rig.noise_std_rad", i, " rad")?;
        if let VelocityEstimator::FilteredDifference { cutoff_rad_s } = j.velocity {
            check_sign(cutoff_rad_s, true, "rig.velocity.cutoff_rad_s", i, " rad/s")?;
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
        check_sign(j.amplifier_gain, true, "rig.amplifier_gain", i, "")?;
        check_sign(
            j.lag_time_constant_s,
            false,
            "rig.lag_time_constant_s",
            i,
            " s",
        )?;
        if let Some(f) = j.friction {
            for (name, v) in [
                ("rig.friction.coulomb_positive_nm", f.coulomb_positive_nm),
                ("rig.friction.coulomb_negative_nm", f.coulomb_negative_nm),
            ] {
                check_sign(v, false, name, i, " N m")?;
            }
            if let Some(s) = f.stribeck {
                check_sign(
                    s.static_nm,
                    false,
                    "rig.friction.stribeck.static_nm",
                    i,
                    " N m",
                )?;
                check_sign(
                    s.velocity_rad_s,
                    true,
                    "rig.friction.stribeck.velocity_rad_s",
                    i,
                    " rad/s",
                )?;
            }
            if let Some(v) = f.smooth_velocity_rad_s {
                check_sign(v, true, "rig.friction.smooth_velocity_rad_s", i, " rad/s")?;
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
        // A command delayed beyond the run never arrives; refusing it also keeps k + delay
        // far from overflow.
        if delay_steps > plan.n_steps as f64 {
            return Err(invalid(
                "rig.delay_samples",
                format!(
                    "a delay of {} samples ({delay_steps} steps) is longer than the run ({} steps)",
                    rig.delay_samples, plan.n_steps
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
    pub(super) fn simulate_rig<C: Controller<N> + ?Sized, O: Observe<N>>(
        &self,
        method: Fixed,
        c: &C,
        mut observe: O,
    ) -> Result<(), SimError> {
        let Some(rp) = &self.rig else {
            return Ok(());
        };
        let rig = &rp.rig;
        let h = self.config.step;
        let hold = self.hold.max(1);
        let ts = hold as f64 * h;
        let lim = self.config.torque_limits;
        let mut y = self.start();
        let mut vel: [VelocityState; N] = std::array::from_fn(|i| {
            VelocityState::new(&rig.joints[i].velocity, ts, self.config.qd0[i])
        });
        let mut rng = ChaCha8Rng::seed_from_u64(rig.noise_seed);
        // Commands in flight: (step from which it applies, command, the law's output).
        let mut line: VecDeque<(usize, [f64; N], [f64; N])> =
            VecDeque::with_capacity((rp.delay_steps / hold).min(64) + 2);
        // The actuator's input (after D/A and gain; zero until the first command arrives)
        // and its output at the start of the step.
        let mut applied = [0.0; N];
        let mut applied_u = [0.0; N];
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
                        VelocityEstimator::Exact {} => y.v[i],
                        _ => vel[i].update(k == 0, ym[i]),
                    };
                    e[i] = r0.q[i] - ym[i];
                    ed[i] = r0.v[i] - v;
                }
                let u = c.feedback(&e, &ed) + r0.ff;
                let mut cmd = [0.0; N];
                for (i, j) in rig.joints.iter().enumerate() {
                    let uq = match j.dac_bits {
                        Some(b) => dac(u[i], lim[i], b),
                        None => u[i],
                    };
                    cmd[i] = j.amplifier_gain * uq;
                }
                line.push_back((k + rp.delay_steps, cmd, std::array::from_fn(|i| u[i])));
            }
            while let Some(&(at, cmd, u)) = line.front() {
                if at > k {
                    break;
                }
                applied = cmd;
                applied_u = u;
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
            observe(k, &r0.q, &State { q: qm, v: y.v }, &tau, &applied_u);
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
            check_finite(&y, (k + 1) as f64 * h)?;
        }
        Ok(())
    }
}

/// The position noise of one run: the ChaCha8 stream seeded with the rig's `noise_seed`,
/// one standard normal draw per noisy joint (in joint order) at every logged sample, as
/// [`SimPlan::simulate_rig`] draws them. The lockstep batch draws once for all its lanes:
/// they run the same plan, so each lane sees the sequence its own run would draw.
pub(crate) struct RigNoise<const N: usize> {
    rng: ChaCha8Rng,
    /// Standard deviation per joint, rad.
    std: [f64; N],
    any: bool,
}

impl<const N: usize> RigNoise<N> {
    /// The stream of `rig` before its first sample.
    pub(crate) fn new(rig: &Rig<N>) -> Self {
        RigNoise {
            rng: ChaCha8Rng::seed_from_u64(rig.noise_seed),
            std: std::array::from_fn(|i| rig.joints[i].noise_std_rad),
            any: rig.joints.iter().any(|j| j.noise_std_rad > 0.0),
        }
    }

    /// The next sample's noise terms `std_i n_i`, rad (0 for joints without noise, which
    /// [`RigLanes::measure`] does not add).
    #[inline(always)]
    pub(crate) fn draw(&mut self) -> [f64; N] {
        let mut out = [0.0; N];
        if self.any {
            for (o, s) in out.iter_mut().zip(self.std) {
                if s > 0.0 {
                    *o = s * self.rng.sample::<f64, _>(StandardNormal);
                }
            }
        }
        out
    }
}

/// A command in flight: the step from which it applies, the command per joint and lane
/// (N m) and the law's output it came from (N m, before D/A and gain).
type InFlight<const N: usize, const K: usize> = (usize, [[f64; K]; N], [[f64; K]; N]);

/// The rig's per-sample work for K lanes of one plan, `[joint][lane]`, lane by lane in
/// scalar code, in the operations and order of [`SimPlan::simulate_rig`]: measurement,
/// velocity estimation, errors, D/A, gain, delay line, lag. K = 1 is the scalar 2-DOF fast
/// path; the lockstep batch runs K candidates in SIMD registers, so both give the
/// same bits.
pub(crate) struct RigLanes<'a, const N: usize, const K: usize> {
    rp: &'a RigPlan<N>,
    vel: [[VelocityState; K]; N],
    /// Commands in flight, oldest first.
    line: VecDeque<InFlight<N, K>>,
    /// The actuator's input after D/A and gain, N m (0 until the first command arrives).
    pub(crate) applied: [[f64; K]; N],
    /// The law's output (N m) the applied command came from, whose saturation the metrics
    /// count (0 until the first command arrives).
    pub(crate) applied_u: [[f64; K]; N],
    /// The actuator's output at the step's start, N m.
    act: [[f64; K]; N],
}

impl<'a, const N: usize, const K: usize> RigLanes<'a, N, K> {
    /// Before the first sample: controller period `ts` (s), initial velocities `qd0`
    /// (rad/s, the velocity estimate at k = 0).
    pub(crate) fn new(rp: &'a RigPlan<N>, ts: f64, qd0: &Vector<N>) -> Self {
        RigLanes {
            rp,
            vel: std::array::from_fn(|i| {
                [VelocityState::new(&rp.rig.joints[i].velocity, ts, qd0[i]); K]
            }),
            // At most delay_steps / hold + 1 in flight; a long delay grows the line.
            line: VecDeque::with_capacity(rp.delay_steps.min(64) + 2),
            applied: [[0.0; K]; N],
            applied_u: [[0.0; K]; N],
            act: [[0.0; K]; N],
        }
    }

    /// The actuator's output at the step's start, N m.
    #[inline(always)]
    pub(crate) fn act(&self) -> &[[f64; K]; N] {
        &self.act
    }

    /// The measured positions `encoder(q - offset + noise)` (rad) of the true positions `q`
    /// (rad) with this sample's `noise` ([`RigNoise::draw`]).
    #[inline(always)]
    pub(crate) fn measure(&self, q: &[[f64; K]; N], noise: &[f64; N]) -> [[f64; K]; N] {
        let mut ym = [[0.0; K]; N];
        for (i, j) in self.rp.rig.joints.iter().enumerate() {
            for l in 0..K {
                let mut x = q[i][l] - j.offset_rad;
                if j.noise_std_rad > 0.0 {
                    x += noise[i];
                }
                ym[i][l] = match j.encoder {
                    Some(e) => e.read(x),
                    None => x,
                };
            }
        }
        ym
    }

    /// At a controller sample (`first`: k = 0): the errors `e = qd - y` (rad) and
    /// `ed = qd' - v` (rad/s) the law sees, from the reference `r`, the measured positions
    /// `ym` and the true velocities `qd` (rad/s, read by an exact estimator).
    #[inline(always)]
    pub(crate) fn errors(
        &mut self,
        first: bool,
        r: &Reference<N>,
        ym: &[[f64; K]; N],
        qd: &[[f64; K]; N],
    ) -> ([[f64; K]; N], [[f64; K]; N]) {
        let mut e = [[0.0; K]; N];
        let mut ed = [[0.0; K]; N];
        for (i, j) in self.rp.rig.joints.iter().enumerate() {
            for l in 0..K {
                let v = match j.velocity {
                    VelocityEstimator::Exact {} => qd[i][l],
                    _ => self.vel[i][l].update(first, ym[i][l]),
                };
                e[i][l] = r.q[i] - ym[i][l];
                ed[i][l] = r.v[i] - v;
            }
        }
        (e, ed)
    }

    /// Queues the law's output `u` (N m) computed at step `k`: D/A against `lim` (N m),
    /// amplifier gain; it applies from step k + delay, and `u` with it.
    #[inline(always)]
    pub(crate) fn command(&mut self, k: usize, u: &[[f64; K]; N], lim: &[f64; N]) {
        let mut cmd = [[0.0; K]; N];
        for (i, j) in self.rp.rig.joints.iter().enumerate() {
            for l in 0..K {
                let uq = match j.dac_bits {
                    Some(b) => dac(u[i][l], lim[i], b),
                    None => u[i][l],
                };
                cmd[i][l] = j.amplifier_gain * uq;
            }
        }
        self.line.push_back((k + self.rp.delay_steps, cmd, *u));
    }

    /// The commands due at step k become the actuator's input.
    #[inline(always)]
    pub(crate) fn apply(&mut self, k: usize) {
        while let Some(&(at, cmd, u)) = self.line.front() {
            if at > k {
                break;
            }
            self.applied = cmd;
            self.applied_u = u;
            self.line.pop_front();
        }
    }

    /// The applied torque at stage `i` of the step (N m): the lag's output there,
    /// `clip(applied + (act - applied) decay_i, lim)`.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // [joint][lane] index loops, as in the batch
    pub(crate) fn torque(&self, i: usize, lim: &[f64; N]) -> [[f64; K]; N] {
        let d = &self.rp.decay[i];
        let mut tau = [[0.0; K]; N];
        for j in 0..N {
            for l in 0..K {
                let (a, x) = (self.applied[j][l], self.act[j][l]);
                tau[j][l] = clip(a + (x - a) * d[j], lim[j]);
            }
        }
        tau
    }

    /// The lag's output at the next step's start.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // [joint][lane] index loops, as in the batch
    pub(crate) fn advance(&mut self) {
        let d = &self.rp.decay_step;
        for j in 0..N {
            for l in 0..K {
                let (a, x) = (self.applied[j][l], self.act[j][l]);
                self.act[j][l] = a + (x - a) * d[j];
            }
        }
    }
}

/// Steps per controller sample as a countdown: `due()` at steps 0, hold, 2 hold, ...
/// (the loops' `k % hold == 0` without a division per step).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Sampler {
    hold: usize,
    left: usize,
}

impl Sampler {
    /// Before step 0; `hold` >= 1.
    pub(crate) fn new(hold: usize) -> Self {
        Sampler {
            hold: hold.max(1),
            left: 0,
        }
    }

    /// Whether the current step is a controller sample; then moves to the next step.
    #[inline(always)]
    pub(crate) fn due(&mut self) -> bool {
        let due = self.left == 0;
        self.left = if due { self.hold - 1 } else { self.left - 1 };
        due
    }
}

/// The lanes' `[q1, q2]` or `[q1', q2']` of `y` (components `i0`, `i0 + 1`) as one lane
/// per joint (only called with N = 2).
#[inline(always)]
fn lane1<const N: usize>(y: &[f64; 4], i0: usize) -> [[f64; 1]; N] {
    let mut out = [[0.0; 1]; N];
    out[0][0] = y[i0];
    out[1][0] = y[i0 + 1];
    out
}

/// One lane per joint as a vector.
#[inline(always)]
fn unlane<const N: usize>(x: &[[f64; 1]; N]) -> Vector<N> {
    Vector::<N>::from_fn(|i, _| x[i][0])
}

/// Stages 2..=6 of one step of the 2-DOF rig fast path: the stage torques are fixed by
/// the rig (held command through the lag), the angles rotated from the step's start.
struct RigStages2<'a> {
    arm: &'a TwoLinkArm,
    /// Applied torque at each stage, N m.
    tau: [[f64; 2]; 6],
    q0: [f64; 2],
    sc0: ([f64; 2], [f64; 2]),
}

impl Slopes<[f64; 4]> for RigStages2<'_> {
    #[inline(always)]
    fn slope(&mut self, i: usize, y: &[f64; 4]) -> [f64; 4] {
        let sc = sin_cos2_near([y[0], y[1]], self.q0, self.sc0);
        let a = self.arm.accel_sc(sc, [y[2], y[3]], self.tau[i]);
        [y[2], y[3], a[0], a[1]]
    }
}

impl<P: RobotModel<N>, const N: usize> SimPlan<P, N> {
    /// Whether the rig loop runs specialised ([`SimPlan::simulate_rig_two_link`]): a rig,
    /// the closed-form 2-DOF arm, DP5, no friction law. The lockstep batch applies to the
    /// same plans.
    pub(crate) fn rig_two_link(&self) -> Option<(&TwoLinkArm, &RigPlan<N>)> {
        let rp = self.rig.as_ref()?;
        if N == 2
            && self.config.integrator == IntegratorKind::Dp5
            && self.friction.is_none()
            && self.slots_per_step == 5
        {
            return self.plant.as_two_link().map(|arm| (arm, rp));
        }
        None
    }

    /// The rig of a plan whose rig loop the serial-chain lockstep can run: a rig, DP5, no
    /// friction law (the loop it mirrors is [`SimPlan::simulate_rig`]).
    pub(crate) fn rig_chain(&self) -> Option<&RigPlan<N>> {
        let rp = self.rig.as_ref()?;
        (self.config.integrator == IntegratorKind::Dp5
            && self.friction.is_none()
            && self.slots_per_step == 5)
            .then_some(rp)
    }

    /// [`SimPlan::simulate_rig`] for the 2-DOF arm with DP5 and no friction law: the same
    /// operations on `[q1, q2, q1', q2']` arrays, with the stage sines and cosines rotated
    /// from the step's start ([`sin_cos2_near`]) and one finiteness test per step, as
    /// `simulate_dp5_two_link` does for the continuous controller. The command is computed
    /// once per controller sample and held; the rig's work is [`RigLanes`] with one lane.
    /// Agrees with the generic rig loop up to rounding (tested).
    pub(super) fn simulate_rig_two_link<C: Controller<N> + ?Sized, O: Observe<N>>(
        &self,
        arm: &TwoLinkArm,
        rp: &RigPlan<N>,
        c: &C,
        mut observe: O,
    ) -> Result<(), SimError> {
        debug_assert!(N == 2);
        let h = self.config.step;
        let hold = self.hold.max(1);
        let lim: [f64; N] = std::array::from_fn(|i| self.config.torque_limits[i]);
        let mut y = self.start2();
        let mut noise = RigNoise::new(&rp.rig);
        let mut rig = RigLanes::<N, 1>::new(rp, hold as f64 * h, &self.config.qd0);
        let mut sampler = Sampler::new(hold);
        let measured = rp.rig.metrics_from == PositionSource::Measured;
        for k in 0..=self.n_steps {
            let r0 = &self.refs[k * 5];
            let ym = rig.measure(&lane1(&y, 0), &noise.draw());
            if sampler.due() {
                let (e, ed) = rig.errors(k == 0, r0, &ym, &lane1(&y, 2));
                let u = c.feedback(&unlane(&e), &unlane(&ed)) + r0.ff;
                let u: [[f64; 1]; N] = std::array::from_fn(|i| [u[i]]);
                rig.command(k, &u, &lim);
            }
            rig.apply(k);
            let tau = rig.torque(0, &lim);
            let mut s = state2::<N>(&y);
            if measured {
                s.q = unlane(&ym);
            }
            let u: [f64; N] = std::array::from_fn(|i| rig.applied_u[i][0]);
            observe(k, &r0.q, &s, &unlane(&tau), &u);
            if k == self.n_steps {
                break;
            }
            let mut stages = RigStages2 {
                arm,
                tau: [[0.0; 2]; 6],
                q0: [y[0], y[1]],
                sc0: sin_cos2([y[0], y[1]]),
            };
            for (i, t) in stages.tau.iter_mut().enumerate() {
                let ti = if i == 0 { tau } else { rig.torque(i, &lim) };
                *t = [ti[0][0], ti[1][0]];
            }
            let a = arm.accel_sc(stages.sc0, [y[2], y[3]], stages.tau[0]);
            let k1 = [y[2], y[3], a[0], a[1]];
            y = dp5_step(&self.dp5, &y, &k1, &mut stages);
            rig.advance();
            check_finite2::<N>(&y, (k + 1) as f64 * h)?;
        }
        Ok(())
    }
}
