//! The closed-loop simulation of one scenario: configuration, validation, precomputation and
//! the allocation-free inner loop (docs/control-laws.md §3, docs/simulation.md §7).
//!
//! [`SimPlan::new`] validates a [`SimConfig`] and, for the fixed-step integrators, evaluates the
//! desired trajectory and the full feedforward of the controller's model at every distinct
//! stage time `t_k + c_i h` once. A simulation of a controller then only computes errors,
//! the controller's feedback, the saturation and the plant's forward dynamics per stage.

use crate::integrator::{
    advance_adaptive, dp5_step, rk4_step, AdaptiveStats, Dp5Weights, OdeState, Slopes, State,
    Tolerances,
};
use crate::metrics::{Metrics, MetricsAcc};
use crate::rig::{Friction, Rig};
use crate::tableau::{Tableau, DP45, DP5, RK4};
use crate::Controller;
use robot::fastmath::{sin_cos2, sin_cos2_near};
use robot::model::{RobotModel, TwoLinkArm};
use robot::trajectory::Trajectory;
use robot::Vector;
use serde::{Deserialize, Serialize};

/// Integration method (docs/simulation.md §7).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum IntegratorKind {
    /// Fixed-step fifth-order Dormand-Prince, Simulink's "ode5" (six stages per step); the
    /// paper's and the default.
    Dp5,
    /// Fixed-step classical Runge-Kutta 4.
    Rk4,
    /// Adaptive Dormand-Prince 5(4) with error control, for reference solutions. Steps are
    /// clamped to land on every sample time. `rtol`, `atol` (rad and rad/s) > 0; fails with
    /// [`SimError::StepSizeCollapsed`] when the step would fall below `h_min` (s).
    ///
    /// With Coulomb friction in the plant the right-hand side jumps with sgn(q'): already at
    /// t = 0 (q' = 0) and at every velocity reversal, where the sgn model chatters while the
    /// joint sticks. The step then shrinks to about atol / jump: expect `StepSizeCollapsed`
    /// (or, with a tiny `h_min`, a very long run). Use it for reference runs of smooth plants.
    Dp45 {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance, rad and rad/s.
        atol: f64,
        /// Smallest step size, s.
        h_min: f64,
    },
}

/// When the control law is evaluated (docs/simulation.md §7).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum ControllerMode {
    /// At every integrator stage, from the stage's state (the paper's simulations).
    Continuous,
    /// At `t = j * period` from the state there, zero-order hold until the next sampling
    /// instant (the real arm). `period` (s) must be a positive integer multiple of the step.
    Sampled {
        /// Sampling period, s.
        period: f64,
    },
}

/// A simulation scenario's numerical settings (docs/simulation.md §7).
#[derive(Clone, Debug, PartialEq)]
pub struct SimConfig<const N: usize> {
    /// Simulated time T, s (10 in the paper); samples `t_k = k * step`, k = 0..=T/step.
    pub duration: f64,
    /// Step size h = sample spacing, s (2.5e-3 in the paper).
    pub step: f64,
    /// Integration method.
    pub integrator: IntegratorKind,
    /// Continuous or sampled controller.
    pub mode: ControllerMode,
    /// Actuator limits, N m (> 0; +inf disables saturation): applied torque is clipped to
    /// `[-limit, limit]`.
    pub torque_limits: Vector<N>,
    /// Start of the steady-state window of the metrics, s (5 in the paper).
    pub steady_state_start: f64,
    /// Initial joint angles, rad.
    pub q0: Vector<N>,
    /// Initial joint velocities, rad/s.
    pub qd0: Vector<N>,
}

impl SimConfig<2> {
    /// The paper's protocol (docs/simulation.md §7): T = 10 s, h = 2.5 ms, DP5, continuous, limits 150/15 N m,
    /// steady state from 5 s, q(0) = q'(0) = 0.
    pub fn paper() -> Self {
        SimConfig {
            duration: 10.0,
            step: 2.5e-3,
            integrator: IntegratorKind::Dp5,
            mode: ControllerMode::Continuous,
            torque_limits: Vector::<2>::new(150.0, 15.0),
            steady_state_start: 5.0,
            q0: Vector::<2>::zeros(),
            qd0: Vector::<2>::zeros(),
        }
    }
}

/// Why a simulation could not be set up or completed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// A configuration value is out of range; `field` names the [`SimConfig`] field.
    #[error("invalid simulation setting `{field}`: {message}")]
    InvalidConfig {
        /// The offending field, e.g. "step", "torque_limits", "mode.period".
        field: &'static str,
        /// What is wrong, with the value.
        message: String,
    },
    /// The state became non-finite (NaN or infinite) at time `t` (s) on `joint` (0-based).
    #[error("simulation diverged at t = {t} s (joint {})", joint + 1)]
    Diverged {
        /// End time of the step that produced the non-finite state, s.
        t: f64,
        /// 0-based joint index.
        joint: usize,
    },
    /// The adaptive integrator could not meet its tolerance with a step of at least h_min.
    #[error(
        "adaptive step size collapsed to {h:e} s at t = {t} s (below h_min); typical causes: \
         Coulomb friction's discontinuity at zero velocity, saturation switching, divergence; \
         loosen rtol/atol, lower h_min or use a fixed-step integrator"
    )]
    StepSizeCollapsed {
        /// Time where no acceptable step was found, s.
        t: f64,
        /// The last rejected step size, s.
        h: f64,
    },
    /// The adaptive integrator used its whole step budget (by default
    /// [`crate::integrator::MAX_ADAPTIVE_STEPS`]) before the end of the run.
    #[error(
        "adaptive integrator gave up at t = {t} s after its budget of {steps} steps (step size \
         {h:e} s): the solution crawls, typically at Coulomb friction's discontinuity while a \
         joint sticks; raise h_min_s, loosen rtol/atol, use a fixed-step integrator (dp5), or \
         raise the budget (scenario: simulation.integrator.max_steps)"
    )]
    StepBudgetExceeded {
        /// Time reached, s.
        t: f64,
        /// Steps taken (accepted + rejected).
        steps: u64,
        /// Step size when it gave up, s.
        h: f64,
    },
    /// The desired trajectory or the feedforward is not finite at time `t` (s).
    #[error("desired trajectory or feedforward not finite at t = {t} s")]
    NonFiniteReference {
        /// Time, s.
        t: f64,
    },
}

/// Relative excess over the torque limit below which a clipped sample is not counted as
/// saturated in [`crate::JointMetrics::saturated_fraction`] (the torque is clipped anyway).
pub const SATURATION_TOLERANCE: f64 = 1e-9;

/// Largest number of steps a plan accepts (bounds the precomputed tables: ~240 bytes per DP5
/// step for 2 joints).
pub const MAX_STEPS: usize = 2_000_000;

/// The fixed-step methods (their steps are written out in [`crate::integrator`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Fixed {
    Dp5,
    Rk4,
}

/// What the loops call at every sample k = 0..=N: `observe(k, qd(t_k), y(t_k), tau(t_k),
/// u(t_k))` ([`SimPlan::simulate`]).
pub(crate) trait Observe<const N: usize>:
    FnMut(usize, &Vector<N>, &State<N>, &Vector<N>, &[f64; N])
{
}

impl<const N: usize, F: FnMut(usize, &Vector<N>, &State<N>, &Vector<N>, &[f64; N])> Observe<N>
    for F
{
}

/// Desired state and feedforward at one stage time.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Reference<const N: usize> {
    pub(crate) q: Vector<N>,
    pub(crate) v: Vector<N>,
    pub(crate) ff: Vector<N>,
}

/// Result of [`SimPlan::run`]: the metrics and the full log.
#[derive(Clone, Debug, PartialEq)]
pub struct SimOutput<const N: usize> {
    /// docs/simulation.md §7 figures.
    pub metrics: Metrics<N>,
    /// Samples k = 0..=N.
    pub log: SimLog<N>,
}

/// Logged samples `t_k = k h`, k = 0..=N (all vectors have the same length).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct SimLog<const N: usize> {
    /// Sample times, s.
    pub t: Vec<f64>,
    /// Desired joint angles qd(t_k), rad.
    pub qd: Vec<Vector<N>>,
    /// Actual joint angles q(t_k), rad.
    pub q: Vec<Vector<N>>,
    /// Applied (saturated) torque at t_k, N m.
    pub tau: Vec<Vector<N>>,
}

/// Everything that does not depend on the controller under test, precomputed once
/// (desired states and feedforward at every stage time). `Send + Sync`: share it by
/// reference between threads.
pub struct SimPlan<P: RobotModel<N>, const N: usize> {
    plant: P,
    controller_model: Box<dyn RobotModel<N>>,
    trajectory: Box<dyn Trajectory<N>>,
    config: SimConfig<N>,
    n_steps: usize,
    k_ss: u64,
    /// Steps per controller sample (0 = continuous).
    hold: usize,
    /// References, `slots_per_step` per step plus one at t_N (fixed-step integrators only);
    /// shared with the plans built from this one by [`SimPlan::new_like`].
    refs: std::sync::Arc<Vec<Reference<N>>>,
    slots_per_step: usize,
    /// Stage i of step k uses `refs[k * slots_per_step + slot[i]]`.
    slot: [usize; 8],
    /// The DP5 weights `h a_ij`, `h b_i` at the configured step.
    dp5: Dp5Weights,
    /// Sensing and actuation between the law and the arm ([`SimPlan::with_rig`]).
    rig: Option<rig_loop::RigPlan<N>>,
    /// The rig's friction laws, added to the plant's wherever its slope is computed.
    friction: Option<[Option<Friction>; N]>,
    /// Step budget of the adaptive integrator ([`SimPlan::with_adaptive_budget`]).
    adaptive_budget: u64,
}

pub(crate) mod rig_loop;

impl<P: RobotModel<N>, const N: usize> std::fmt::Debug for SimPlan<P, N> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimPlan")
            .field("config", &self.config)
            .field("n_steps", &self.n_steps)
            .finish_non_exhaustive()
    }
}

fn invalid(field: &'static str, message: String) -> SimError {
    SimError::InvalidConfig { field, message }
}

/// Integer `m >= 1` with `m * step == x` within 1e-9 relative, or None.
fn multiple_of(x: f64, step: f64) -> Option<usize> {
    let m = (x / step).round();
    if (1.0..=1e15).contains(&m) && (m * step - x).abs() <= 1e-9 * x.abs().max(step) {
        Some(m as usize)
    } else {
        None
    }
}

fn validate<const N: usize>(c: &SimConfig<N>) -> Result<(usize, u64, usize), SimError> {
    if !(c.step.is_finite() && c.step > 0.0) {
        return Err(invalid(
            "step",
            format!("must be finite and > 0 s, got {}", c.step),
        ));
    }
    if !(c.duration.is_finite() && c.duration > 0.0) {
        return Err(invalid(
            "duration",
            format!("must be finite and > 0 s, got {}", c.duration),
        ));
    }
    let n_steps = multiple_of(c.duration, c.step).ok_or_else(|| {
        invalid(
            "duration",
            format!(
                "must be a whole multiple of the step {} s, got {} s",
                c.step, c.duration
            ),
        )
    })?;
    if n_steps > MAX_STEPS {
        return Err(invalid(
            "duration",
            format!(
                "{n_steps} steps of {} s exceed the limit of {MAX_STEPS}",
                c.step
            ),
        ));
    }
    for (i, l) in c.torque_limits.iter().enumerate() {
        if l.is_nan() || *l <= 0.0 {
            return Err(invalid(
                "torque_limits",
                format!("joint {}: must be > 0 N m, got {l}", i + 1),
            ));
        }
    }
    if !(c.steady_state_start >= 0.0 && c.steady_state_start <= c.duration) {
        return Err(invalid(
            "steady_state_start",
            format!(
                "must lie in [0, {}] s, got {}",
                c.duration, c.steady_state_start
            ),
        ));
    }
    for (name, v) in [("q0", &c.q0), ("qd0", &c.qd0)] {
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(invalid(
                name,
                format!("joint {}: must be finite, got {}", i + 1, v[i]),
            ));
        }
    }
    let hold = match c.mode {
        ControllerMode::Continuous => 0,
        ControllerMode::Sampled { period } => {
            if !(period.is_finite() && period > 0.0) {
                return Err(invalid(
                    "mode.period",
                    format!("must be finite and > 0 s, got {period}"),
                ));
            }
            multiple_of(period, c.step).ok_or_else(|| {
                // The largest step at most the one given that divides both the period and
                // the duration: period / k from the smallest k with period / k <= step.
                let k = (period / c.step).ceil().max(1.0);
                let fits = (0..64)
                    .map(|i| period / (k + i as f64))
                    .find(|h| multiple_of(c.duration, *h).is_some());
                invalid(
                    "mode.period",
                    format!(
                        "must be a whole multiple of the step {} s, got {period} s{}",
                        c.step,
                        fits.map_or(String::new(), |h| format!(
                            " (a step of {h} s would work: the period and the duration are \
                             whole multiples of it)"
                        ))
                    ),
                )
            })?
        }
    };
    if let IntegratorKind::Dp45 { rtol, atol, h_min } = c.integrator {
        for (name, v) in [("integrator.rtol", rtol), ("integrator.atol", atol)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(invalid(name, format!("must be finite and > 0, got {v}")));
            }
        }
        if !(h_min.is_finite() && h_min > 0.0 && h_min <= c.step) {
            return Err(invalid(
                "integrator.h_min",
                format!("must be > 0 and at most the step {} s, got {h_min}", c.step),
            ));
        }
    }
    // First sample in the steady-state window: smallest k with k h >= start (1e-9 h slack
    // so that 5.0 / 0.0025 counts k = 2000 whatever the rounding of k h).
    let k_ss = ((c.steady_state_start / c.step) - 1e-9).ceil().max(0.0) as u64;
    Ok((n_steps, k_ss, hold))
}

/// Distinct stage nodes of a tableau (c = 1 excluded: it is the next step's c = 0) and the
/// slot of each stage.
fn stage_slots<const S: usize>(tab: &Tableau<S>) -> (Vec<f64>, [usize; 8]) {
    let mut nodes: Vec<f64> = Vec::new();
    let mut slot = [0; 8];
    for (i, s) in slot.iter_mut().enumerate().take(S) {
        let c = tab.c[i];
        *s = if c == 1.0 {
            usize::MAX
        } else if let Some(j) = nodes.iter().position(|&x| x == c) {
            j
        } else {
            nodes.push(c);
            nodes.len() - 1
        };
    }
    let u = nodes.len();
    for s in slot.iter_mut().take(S) {
        if *s == usize::MAX {
            *s = u;
        }
    }
    (nodes, slot)
}

impl<P: RobotModel<N>, const N: usize> SimPlan<P, N> {
    /// Validates `config` and precomputes the references. `controller_model` is the model
    /// the feedforward of (11)/(16) is computed from (nominal parameters; its Coulomb
    /// friction is never used); `plant` is the simulated arm.
    pub fn new(
        plant: P,
        controller_model: Box<dyn RobotModel<N>>,
        trajectory: Box<dyn Trajectory<N>>,
        config: SimConfig<N>,
    ) -> Result<Self, SimError> {
        Self::build(plant, controller_model, trajectory, config, None)
    }

    /// [`SimPlan::new`] for a plant variant of `donor` (docs/rig.md §9.6): when `config` has
    /// `donor`'s time grid (step, duration, integrator), the references are `donor`'s,
    /// shared rather than computed again. They are then exactly those [`SimPlan::new`] would
    /// compute **provided `controller_model` and `trajectory` are the ones `donor` was built
    /// from** (the caller's promise; the plant, the limits, the initial state and the rest of
    /// `config` may differ). Otherwise this is [`SimPlan::new`].
    pub fn new_like<Q: RobotModel<N>>(
        plant: P,
        controller_model: Box<dyn RobotModel<N>>,
        trajectory: Box<dyn Trajectory<N>>,
        config: SimConfig<N>,
        donor: &SimPlan<Q, N>,
    ) -> Result<Self, SimError> {
        let (a, b) = (&config, &donor.config);
        let same_grid = a.step.to_bits() == b.step.to_bits()
            && a.duration.to_bits() == b.duration.to_bits()
            && a.integrator == b.integrator;
        let refs = same_grid.then(|| donor.refs.clone());
        Self::build(plant, controller_model, trajectory, config, refs)
    }

    /// Whether this plan and `other` share one table of references ([`SimPlan::new_like`]).
    pub fn shares_references_with<Q: RobotModel<N>>(&self, other: &SimPlan<Q, N>) -> bool {
        std::sync::Arc::ptr_eq(&self.refs, &other.refs)
    }

    /// [`SimPlan::new`], with the references `shared` if given.
    fn build(
        plant: P,
        controller_model: Box<dyn RobotModel<N>>,
        trajectory: Box<dyn Trajectory<N>>,
        config: SimConfig<N>,
        shared: Option<std::sync::Arc<Vec<Reference<N>>>>,
    ) -> Result<Self, SimError> {
        let (n_steps, k_ss, hold) = validate(&config)?;
        let (nodes, slot) = match config.integrator {
            IntegratorKind::Dp5 => stage_slots(&DP5),
            IntegratorKind::Rk4 => stage_slots(&RK4),
            IntegratorKind::Dp45 { .. } => (Vec::new(), [0; 8]),
        };
        let h = config.step;
        let mut refs = Vec::new();
        if shared.is_some() {
            // The donor's grid: its references, which it validated.
        } else if !nodes.is_empty() {
            refs.reserve_exact(n_steps * nodes.len() + 1);
            for k in 0..=n_steps {
                for &c in if k == n_steps {
                    &nodes[..1]
                } else {
                    &nodes[..]
                } {
                    let t = (k as f64 + c) * h;
                    refs.push(finite_reference(&*controller_model, &*trajectory, t)?);
                }
            }
        } else {
            // The adaptive integrator samples the reference where its steps fall; check it
            // on the output grid now, so that a trajectory that is not finite is an error
            // of the scenario (naming its file) rather than of a run.
            for k in 0..=n_steps {
                finite_reference(&*controller_model, &*trajectory, k as f64 * h)?;
            }
        }
        Ok(SimPlan {
            dp5: Dp5Weights::new(config.step),
            plant,
            controller_model,
            trajectory,
            config,
            n_steps,
            k_ss,
            hold,
            refs: shared.unwrap_or_else(|| std::sync::Arc::new(refs)),
            slots_per_step: nodes.len(),
            slot,
            rig: None,
            friction: None,
            adaptive_budget: crate::integrator::MAX_ADAPTIVE_STEPS,
        })
    }

    /// This plan with a budget of `steps` (accepted plus rejected, >= 1) for the adaptive
    /// integrator over the whole run, instead of [`crate::integrator::MAX_ADAPTIVE_STEPS`].
    pub fn with_adaptive_budget(mut self, steps: u64) -> Result<Self, SimError> {
        if steps == 0 {
            return Err(invalid(
                "integrator.max_steps",
                "must be at least 1 step".into(),
            ));
        }
        self.adaptive_budget = steps;
        Ok(self)
    }

    /// This plan with the sensing, actuation and friction of `rig` between the control law
    /// and the arm (docs/rig.md §9.3). Sensing, delay, quantisation, gains and lag need a
    /// sampled controller and a fixed-step integrator; friction laws alone work in every
    /// mode. A rig with nothing in it leaves the plan as it was.
    pub fn with_rig(mut self, rig: Rig<N>) -> Result<Self, SimError> {
        if let Some(f) = rig_loop::friction_of(&rig) {
            self.friction = Some(f);
        }
        self.rig = rig_loop::RigPlan::new(&self, rig)?;
        Ok(self)
    }

    /// The rig the plan simulates, if any.
    pub fn rig(&self) -> Option<&Rig<N>> {
        self.rig.as_ref().map(|r| &r.rig)
    }

    /// Whether the plan simulates anything besides the plain plant and law (a rig or friction
    /// laws): then the continuous controller's specialised and lockstep paths do not apply;
    /// a rig without friction laws on the 2-DOF arm with DP5 has its own (`rig_loop`,
    /// [`crate::batch`]).
    pub fn has_rig(&self) -> bool {
        self.rig.is_some() || self.friction.is_some()
    }

    /// Steps per controller sample (0: continuous controller).
    pub(crate) fn hold(&self) -> usize {
        self.hold
    }

    /// The DP5 weights at the configured step (the lockstep loops share them).
    pub(crate) fn dp5_weights(&self) -> &Dp5Weights {
        &self.dp5
    }

    /// Index of the first steady-state sample (the lockstep loops share it).
    pub(crate) fn k_ss(&self) -> u64 {
        self.k_ss
    }

    /// The precomputed stage references (fixed-step integrators: `slots_per_step` per step
    /// plus one at t_N; for DP5 five per step) and the slots per step.
    pub(crate) fn refs(&self) -> (&[Reference<N>], usize) {
        (&self.refs, self.slots_per_step)
    }

    /// The validated configuration.
    pub fn config(&self) -> &SimConfig<N> {
        &self.config
    }

    /// The simulated arm.
    pub fn plant(&self) -> &P {
        &self.plant
    }

    /// The model the feedforward is computed from.
    pub fn controller_model(&self) -> &dyn RobotModel<N> {
        &*self.controller_model
    }

    /// The desired trajectory.
    pub fn trajectory(&self) -> &dyn Trajectory<N> {
        &*self.trajectory
    }

    /// Number of steps N = duration / step (samples k = 0..=N).
    pub fn n_steps(&self) -> usize {
        self.n_steps
    }

    /// The metrics accumulator of this plan (with the torque increments when it has a rig).
    fn metrics_acc(&self) -> MetricsAcc<N> {
        let lim = std::array::from_fn(|i| self.config.torque_limits[i]);
        let acc = MetricsAcc::<N>::new(self.config.step, self.k_ss, &lim);
        match &self.rig {
            Some(_) => acc.with_increments(self.hold.max(1) as u64),
            None => acc,
        }
    }

    /// Metrics of the closed loop with controller `c`, streaming: no log, no allocation
    /// besides the returned `Vec` of N joints.
    pub fn metrics<C: Controller<N> + ?Sized>(&self, c: &C) -> Result<Metrics<N>, SimError> {
        let mut acc = self.metrics_acc();
        self.simulate(c, |_, qd, y, tau, u| {
            let e = std::array::from_fn(|i| (qd[i] - y.q[i]).to_degrees());
            acc.push(&e, &tau.data.0[0], u);
        })?;
        Ok(acc.finish())
    }

    /// Metrics and the full log of samples k = 0..=N.
    pub fn run<C: Controller<N> + ?Sized>(&self, c: &C) -> Result<SimOutput<N>, SimError> {
        let mut acc = self.metrics_acc();
        let n = self.n_steps + 1;
        let mut log = SimLog {
            t: Vec::with_capacity(n),
            qd: Vec::with_capacity(n),
            q: Vec::with_capacity(n),
            tau: Vec::with_capacity(n),
        };
        let h = self.config.step;
        self.simulate(c, |k, qd, y, tau, u| {
            let e = std::array::from_fn(|i| (qd[i] - y.q[i]).to_degrees());
            acc.push(&e, &tau.data.0[0], u);
            log.t.push(k as f64 * h);
            log.qd.push(*qd);
            log.q.push(y.q);
            log.tau.push(*tau);
        })?;
        Ok(SimOutput {
            metrics: acc.finish(),
            log,
        })
    }

    /// One fixed step of the configured integrator from sample `k` (state `y` at `t_k`) to
    /// `t_{k+1}`, exactly as the simulation loop takes it; in sampled mode the torque is
    /// computed at t_k and held over the step. For benchmarks and tests.
    pub fn step_from<C: Controller<N> + ?Sized>(
        &self,
        c: &C,
        k: usize,
        y: &State<N>,
    ) -> Result<State<N>, SimError> {
        if k >= self.n_steps {
            return Err(invalid(
                "k",
                format!("sample {k} has no step (N = {})", self.n_steps),
            ));
        }
        if self.rig.is_some() {
            return Err(invalid(
                "rig",
                "step_from does not model the rig's sensing and actuation".into(),
            ));
        }
        if N == 2
            && self.config.integrator == IntegratorKind::Dp5
            && self.hold == 0
            && self.friction.is_none()
        {
            if let Some(arm) = self.plant.as_two_link() {
                let lim = [self.config.torque_limits[0], self.config.torque_limits[1]];
                let y2 = [y.q[0], y.q[1], y.v[0], y.v[1]];
                return Ok(state2(&self.dp5_two_link_step(arm, c, lim, k, &y2).0));
            }
        }
        let held =
            (self.hold > 0).then(|| self.command(c, &self.refs[k * self.slots_per_step], y).0);
        match self.config.integrator {
            IntegratorKind::Dp5 => Ok(self.fixed_step(Fixed::Dp5, c, k, y, held)),
            IntegratorKind::Rk4 => Ok(self.fixed_step(Fixed::Rk4, c, k, y, held)),
            IntegratorKind::Dp45 { .. } => Err(invalid(
                "integrator",
                "step_from needs a fixed-step integrator".into(),
            )),
        }
    }

    /// Saturated torque and the command before clipping (N m, whose saturation the metrics
    /// count) for reference `r` and state `y` (docs/control-laws.md §3).
    #[inline(always)]
    fn command<C: Controller<N> + ?Sized>(
        &self,
        c: &C,
        r: &Reference<N>,
        y: &State<N>,
    ) -> (Vector<N>, [f64; N]) {
        let e = r.q - y.q;
        let ed = r.v - y.v;
        let u = c.feedback(&e, &ed) + r.ff;
        let lim = &self.config.torque_limits;
        let tau = Vector::<N>::from_fn(|i, _| {
            // clamp keeps NaN (so a NaN law shows up as divergence, not as -limit).
            u[i].clamp(-lim[i], lim[i])
        });
        (tau, std::array::from_fn(|i| u[i]))
    }

    /// The torque and command of sample `k` at reference `r` and state `y`
    /// ([`SimPlan::command`]): computed at every sample with a continuous controller; in
    /// sampled mode computed into `held` at the controller's samples and held in between.
    #[inline(always)]
    fn sample_command<C: Controller<N> + ?Sized>(
        &self,
        c: &C,
        k: usize,
        r: &Reference<N>,
        y: &State<N>,
        held: &mut (Vector<N>, [f64; N]),
    ) -> (Vector<N>, [f64; N]) {
        if self.hold > 0 {
            if k.is_multiple_of(self.hold) {
                *held = self.command(c, r, y);
            }
            *held
        } else {
            self.command(c, r, y)
        }
    }

    /// The initial state `(q0, qd0)` of the configuration.
    #[inline(always)]
    fn start(&self) -> State<N> {
        State {
            q: self.config.q0,
            v: self.config.qd0,
        }
    }

    /// The initial state as `[q1, q2, q1', q2']` (only called with N = 2).
    #[inline(always)]
    pub(crate) fn start2(&self) -> [f64; 4] {
        let (q0, qd0) = (&self.config.q0, &self.config.qd0);
        [q0[0], q0[1], qd0[0], qd0[1]]
    }

    #[inline(always)]
    fn slope(&self, y: &State<N>, tau: &Vector<N>) -> State<N> {
        let v = match &self.friction {
            None => self.plant.forward_dynamics(&y.q, &y.v, tau),
            Some(f) => {
                let t = Vector::<N>::from_fn(|i, _| {
                    tau[i] - f[i].as_ref().map_or(0.0, |f| f.torque(y.v[i]))
                });
                self.plant.forward_dynamics(&y.q, &y.v, &t)
            }
        };
        State { q: y.v, v }
    }

    /// Step k of a fixed-step method; `held` is the torque in sampled mode.
    #[inline(always)]
    fn fixed_step<C: Controller<N> + ?Sized>(
        &self,
        method: Fixed,
        c: &C,
        k: usize,
        y: &State<N>,
        held: Option<Vector<N>>,
    ) -> State<N> {
        let base = k * self.slots_per_step;
        let tau0 = match held {
            Some(t) => t,
            None => self.command(c, &self.refs[base], y).0,
        };
        let k1 = self.slope(y, &tau0);
        self.fixed_step_k1(method, c, base, y, k1, held)
    }

    #[inline(always)]
    fn fixed_step_k1<C: Controller<N> + ?Sized>(
        &self,
        method: Fixed,
        c: &C,
        base: usize,
        y: &State<N>,
        k1: State<N>,
        held: Option<Vector<N>>,
    ) -> State<N> {
        let refs = &self.refs[base..base + self.slots_per_step + 1];
        let mut f = |i: usize, yi: &State<N>| {
            let tau = match held {
                Some(t) => t,
                None => self.command(c, &refs[self.slot[i]], yi).0,
            };
            self.slope(yi, &tau)
        };
        let h = self.config.step;
        match method {
            Fixed::Dp5 => dp5_step(&self.dp5, y, &k1, &mut f),
            Fixed::Rk4 => rk4_step(h, y, k1, f),
        }
    }

    /// The loop; `observe(k, qd(t_k), y(t_k), tau(t_k), u(t_k))` is called for k = 0..=N,
    /// with tau the applied torque and u the command before clipping (N m).
    fn simulate<C, O>(&self, c: &C, observe: O) -> Result<(), SimError>
    where
        C: Controller<N> + ?Sized,
        O: FnMut(usize, &Vector<N>, &State<N>, &Vector<N>, &[f64; N]),
    {
        match self.config.integrator {
            IntegratorKind::Dp5 => self.simulate_fixed(Fixed::Dp5, c, observe),
            IntegratorKind::Rk4 => self.simulate_fixed(Fixed::Rk4, c, observe),
            IntegratorKind::Dp45 { rtol, atol, h_min } => {
                let max_steps = self.adaptive_budget;
                self.simulate_adaptive(
                    Tolerances {
                        rtol,
                        atol,
                        h_min,
                        max_steps,
                    },
                    c,
                    observe,
                )
            }
        }
    }

    #[inline(always)]
    fn simulate_fixed<C: Controller<N> + ?Sized, O: Observe<N>>(
        &self,
        method: Fixed,
        c: &C,
        mut observe: O,
    ) -> Result<(), SimError> {
        if self.rig.is_some() {
            if method == Fixed::Dp5 {
                if let Some((arm, rp)) = self.rig_two_link() {
                    return self.simulate_rig_two_link(arm, rp, c, observe);
                }
            }
            return self.simulate_rig(method, c, observe);
        }
        if N == 2 && method == Fixed::Dp5 && self.hold == 0 && self.friction.is_none() {
            if let Some(arm) = self.plant.as_two_link() {
                return self.simulate_dp5_two_link(arm, c, observe);
            }
        }
        let h = self.config.step;
        let mut y = self.start();
        let mut held = (Vector::<N>::zeros(), [0.0; N]);
        for k in 0..=self.n_steps {
            let base = k * self.slots_per_step;
            let r0 = &self.refs[base];
            let (tau, sat) = self.sample_command(c, k, r0, &y, &mut held);
            observe(k, &r0.q, &y, &tau, &sat);
            if k == self.n_steps {
                break;
            }
            let k1 = self.slope(&y, &tau);
            let sampled = self.hold > 0;
            y = self.fixed_step_k1(method, c, base, &y, k1, sampled.then_some(tau));
            check_finite(&y, (k + 1) as f64 * h)?;
        }
        Ok(())
    }

    /// The paper's case, specialised: DP5, continuous controller, the 2-DOF arm (N = 2).
    /// The generic loop's operations in the same order on plain `[q1, q2, q1', q2']` arrays:
    /// the DP5 stage sums written out with the products `h a_ij` precomputed, the six stage
    /// references of a step read from one slice, the stages' sines and cosines rotated from
    /// the step's start ([`sin_cos2_near`]), one finiteness test per step. The results
    /// agree with the generic loop up to rounding (tested).
    #[inline(always)]
    fn simulate_dp5_two_link<C: Controller<N> + ?Sized, O: Observe<N>>(
        &self,
        arm: &TwoLinkArm,
        c: &C,
        mut observe: O,
    ) -> Result<(), SimError> {
        let h = self.config.step;
        let lim = [self.config.torque_limits[0], self.config.torque_limits[1]];
        let mut y = self.start2();
        for k in 0..=self.n_steps {
            if k == self.n_steps {
                let r0 = &self.refs[k * 5];
                let (_, tau, u) = self.stage2(arm, c, lim, r0, &y, sin_cos2([y[0], y[1]]));
                observe(k, &r0.q, &state2(&y), &vec2(tau), &commanded(u));
                break;
            }
            let (yn, tau, u) = self.dp5_two_link_step(arm, c, lim, k, &y);
            observe(
                k,
                &self.refs[k * 5].q,
                &state2(&y),
                &vec2(tau),
                &commanded(u),
            );
            y = yn;
            check_finite2::<N>(&y, (k + 1) as f64 * h)?;
        }
        Ok(())
    }

    /// Step k (< N) of [`SimPlan::simulate_dp5_two_link`] from `y` at t_k: the state at
    /// t_{k+1}, and the applied torque and the command at t_k (stage 1).
    #[inline(always)]
    fn dp5_two_link_step<C: Controller<N> + ?Sized>(
        &self,
        arm: &TwoLinkArm,
        c: &C,
        lim: [f64; 2],
        k: usize,
        y: &[f64; 4],
    ) -> ([f64; 4], [f64; 2], [f64; 2]) {
        debug_assert!(N == 2 && self.slots_per_step == 5 && self.slot[..6] == [0, 1, 2, 3, 4, 5]);
        let r = &self.refs[k * 5..k * 5 + 6];
        let q0 = [y[0], y[1]];
        let sc0 = sin_cos2(q0);
        let (k1, tau, u) = self.stage2(arm, c, lim, &r[0], y, sc0);
        let mut stages = Stages2 {
            plan: self,
            arm,
            c,
            lim,
            r,
            q0,
            sc0,
        };
        (dp5_step(&self.dp5, y, &k1, &mut stages), tau, u)
    }

    /// One stage of [`SimPlan::simulate_dp5_two_link`]: slope `[q1', q2', q1'', q2'']`,
    /// applied torque and command at reference `r`, state `y`, with `sc` the sines and
    /// cosines of y's angles.
    #[inline(always)]
    fn stage2<C: Controller<N> + ?Sized>(
        &self,
        arm: &TwoLinkArm,
        c: &C,
        lim: [f64; 2],
        r: &Reference<N>,
        y: &[f64; 4],
        sc: ([f64; 2], [f64; 2]),
    ) -> ([f64; 4], [f64; 2], [f64; 2]) {
        let e = vec2::<N>([r.q[0] - y[0], r.q[1] - y[1]]);
        let ed = vec2::<N>([r.v[0] - y[2], r.v[1] - y[3]]);
        let fb = c.feedback(&e, &ed);
        let u = [fb[0] + r.ff[0], fb[1] + r.ff[1]];
        let tau = [clip(u[0], lim[0]), clip(u[1], lim[1])];
        let acc = arm.accel_sc(sc, [y[2], y[3]], tau);
        ([y[2], y[3], acc[0], acc[1]], tau, u)
    }

    /// DP45 path: references computed on the fly from the boxed model and trajectory.
    fn simulate_adaptive<C: Controller<N> + ?Sized, O: Observe<N>>(
        &self,
        tol: Tolerances,
        c: &C,
        mut observe: O,
    ) -> Result<(), SimError> {
        let h = self.config.step;
        let mut y = self.start();
        let mut h_adapt = h;
        let mut stats = AdaptiveStats::default();
        let mut held = (Vector::<N>::zeros(), [0.0; N]);
        let cm = &*self.controller_model;
        let traj = &*self.trajectory;
        for k in 0..=self.n_steps {
            let t = k as f64 * h;
            let r0 = finite_reference(cm, traj, t)?;
            let (tau, sat) = self.sample_command(c, k, &r0, &y, &mut held);
            observe(k, &r0.q, &y, &tau, &sat);
            if k == self.n_steps {
                break;
            }
            let sampled = self.hold > 0;
            let t1 = (k + 1) as f64 * h;
            // A non-finite slope from a finite stage state (a NaN control law, a singular
            // model): remember where, the run then reports divergence.
            let non_finite = std::cell::Cell::new(None);
            let rhs = |ts: f64, yi: &State<N>| {
                let tau_s = if sampled {
                    tau
                } else {
                    self.command(c, &reference(cm, traj, ts), yi).0
                };
                let k = self.slope(yi, &tau_s);
                if non_finite.get().is_none() && yi.first_non_finite().is_none() {
                    if let Some(j) = k.first_non_finite() {
                        non_finite.set(Some((ts, j)));
                    }
                }
                k
            };
            let step = advance_adaptive(&DP45, &tol, (t, t1), y, &mut h_adapt, &mut stats, rhs);
            // Even a rejected trial with a non-finite slope means the closed loop is undefined
            // there: report it instead of letting the step control steer around it.
            if let Some((t, joint)) = non_finite.get() {
                return Err(SimError::Diverged { t, joint });
            }
            let steps = stats.accepted + stats.rejected;
            let (yn, _) = step.map_err(|e| {
                if e.budget_exhausted {
                    SimError::StepBudgetExceeded {
                        t: e.t,
                        steps,
                        h: e.h,
                    }
                } else {
                    SimError::StepSizeCollapsed { t: e.t, h: e.h }
                }
            })?;
            y = yn;
            check_finite(&y, t1)?;
        }
        Ok(())
    }
}

/// Stages 2..=6 of one step of the 2-DOF fast path (angles rotated from the step's start):
/// a struct rather than a closure, so that every stage is inlined into the step.
struct Stages2<'a, P: RobotModel<N>, C: Controller<N> + ?Sized, const N: usize> {
    plan: &'a SimPlan<P, N>,
    arm: &'a TwoLinkArm,
    c: &'a C,
    lim: [f64; 2],
    /// The step's six stage references.
    r: &'a [Reference<N>],
    q0: [f64; 2],
    sc0: ([f64; 2], [f64; 2]),
}

impl<P: RobotModel<N>, C: Controller<N> + ?Sized, const N: usize> Slopes<[f64; 4]>
    for Stages2<'_, P, C, N>
{
    #[inline(always)]
    fn slope(&mut self, i: usize, y: &[f64; 4]) -> [f64; 4] {
        let sc = sin_cos2_near([y[0], y[1]], self.q0, self.sc0);
        self.plan
            .stage2(self.arm, self.c, self.lim, &self.r[i], y, sc)
            .0
    }
}

/// A 2-vector as `Vector<N>` (only called with N = 2).
#[inline(always)]
fn vec2<const N: usize>(x: [f64; 2]) -> Vector<N> {
    let mut v = Vector::<N>::zeros();
    v[0] = x[0];
    v[1] = x[1];
    v
}

/// `[q1, q2, q1', q2']` as a [`State`] (only called with N = 2).
#[inline(always)]
fn state2<const N: usize>(y: &[f64; 4]) -> State<N> {
    State {
        q: vec2([y[0], y[1]]),
        v: vec2([y[2], y[3]]),
    }
}

/// [`SimError::Diverged`] at time `t` (s) if `y` is not finite (naming the first joint whose
/// angle or velocity is not).
#[inline(always)]
pub(crate) fn check_finite<const N: usize>(y: &State<N>, t: f64) -> Result<(), SimError> {
    match y.first_non_finite() {
        Some(joint) => Err(SimError::Diverged { t, joint }),
        None => Ok(()),
    }
}

/// [`SimError::Diverged`] at time `t` (s) if `[q1, q2, q1', q2']` is not finite (only
/// called with N = 2). One test for the common case: a sum of finite numbers is finite
/// unless it overflows; only then are the components looked at.
#[inline(always)]
pub(crate) fn check_finite2<const N: usize>(y: &[f64; 4], t: f64) -> Result<(), SimError> {
    if !(y[0] + y[1] + y[2] + y[3]).is_finite() {
        return check_finite(&state2::<N>(y), t);
    }
    Ok(())
}

/// `u` clipped to `[-lim, lim]`; NaN stays NaN (so a NaN law shows up as divergence).
#[inline(always)]
pub(crate) fn clip(u: f64, lim: f64) -> f64 {
    let t = if u < -lim { -lim } else { u };
    if t > lim {
        lim
    } else {
        t
    }
}

/// The commands `u` (N m) of [`SimPlan::command`] as N values (only called with N = 2).
#[inline(always)]
fn commanded<const N: usize>(u: [f64; 2]) -> [f64; N] {
    let mut s = [0.0; N];
    s[0] = u[0];
    s[1] = u[1];
    s
}

fn reference<const N: usize>(
    model: &dyn RobotModel<N>,
    traj: &dyn Trajectory<N>,
    t: f64,
) -> Reference<N> {
    let p = traj.eval(t);
    Reference {
        q: p.q,
        v: p.qd,
        ff: model.feedforward(&p.q, &p.qd, &p.qdd),
    }
}

/// [`reference`] at `t` (s), or [`SimError::NonFiniteReference`] if any of its values is
/// not finite.
fn finite_reference<const N: usize>(
    model: &dyn RobotModel<N>,
    traj: &dyn Trajectory<N>,
    t: f64,
) -> Result<Reference<N>, SimError> {
    let r = reference(model, traj, t);
    if r.q
        .iter()
        .chain(r.v.iter())
        .chain(r.ff.iter())
        .all(|x| x.is_finite())
    {
        Ok(r)
    } else {
        Err(SimError::NonFiniteReference { t })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::paper_sfc;
    use robot::model::{sgn, TwoLinkParams};
    use robot::{ExpSine, Matrix};

    /// The paper's arm seen only through the trait (no `as_two_link`): the generic loop.
    struct Generic(TwoLinkArm);
    impl RobotModel<2> for Generic {
        fn mass_matrix(&self, q: &Vector<2>) -> Matrix<2> {
            self.0.mass_matrix(q)
        }
        fn coriolis_matrix(&self, q: &Vector<2>, qd: &Vector<2>) -> Matrix<2> {
            self.0.coriolis_matrix(q, qd)
        }
        fn coriolis_times_qd(&self, q: &Vector<2>, qd: &Vector<2>) -> Vector<2> {
            self.0.coriolis_times_qd(q, qd)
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
        fn forward_dynamics(&self, q: &Vector<2>, qd: &Vector<2>, tau: &Vector<2>) -> Vector<2> {
            self.0.forward_dynamics(q, qd, tau)
        }
    }

    fn arm(coulomb: bool) -> TwoLinkArm {
        let p = TwoLinkParams::paper();
        TwoLinkArm::new(if coulomb { p } else { p.without_coulomb() })
    }

    fn plan<P: RobotModel<2>>(plant: P) -> SimPlan<P, 2> {
        SimPlan::new(
            plant,
            Box::new(arm(true)),
            Box::new(ExpSine::paper()),
            SimConfig::paper(),
        )
        .unwrap()
    }

    fn close(a: &Metrics<2>, b: &Metrics<2>, rel: f64) {
        for (x, y) in a.joints.iter().zip(&b.joints) {
            let pairs = [
                (x.rms_error_deg, y.rms_error_deg),
                (x.rms_error_ss_deg, y.rms_error_ss_deg),
                (x.rms_torque, y.rms_torque),
                (x.rms_torque_ss, y.rms_torque_ss),
                (x.max_abs_torque, y.max_abs_torque),
                (x.overshoot_pct, y.overshoot_pct),
            ];
            // Absolute slack 1e-12 (deg, N m): a steady-state RMS of 5e-4 deg is a difference of
            // angles of ~90 deg, whose rounding is ~1e-14 deg.
            for (p, q) in pairs {
                assert!(
                    (p - q).abs() <= rel * p.abs().max(q.abs()) + 1e-12,
                    "{p} vs {q}"
                );
            }
            assert_eq!(x.saturated_fraction, y.saturated_fraction);
            for (p, q) in [
                (x.rise_time_s, y.rise_time_s),
                (x.settling_time_s, y.settling_time_s),
            ] {
                match (p, q) {
                    (Some(p), Some(q)) => assert!((p - q).abs() <= rel * p.abs(), "{p} vs {q}"),
                    (p, q) => assert_eq!(p, q),
                }
            }
        }
    }

    #[test]
    fn two_link_fast_path_agrees_with_the_generic_loop() {
        // The specialised loop changes only the rounding (the rotated sines and cosines, the
        // branch-free Coulomb sign): both controllers, Coulomb friction on and off.
        for coulomb in [true, false] {
            let fast = plan(arm(coulomb));
            let generic = plan(Generic(arm(coulomb)));
            assert!(fast.plant().as_two_link().is_some());
            assert!(generic.plant().as_two_link().is_none());
            let pd = crate::testing::paper_pd();
            close(
                &fast.metrics(&pd).unwrap(),
                &generic.metrics(&pd).unwrap(),
                1e-11,
            );
            let s = paper_sfc();
            close(
                &fast.metrics(&s).unwrap(),
                &generic.metrics(&s).unwrap(),
                1e-11,
            );
            // One step from an arbitrary state, as step_from takes it.
            let y = State {
                q: Vector::<2>::new(1.2, 0.9),
                v: Vector::<2>::new(0.3, -0.5),
            };
            let a = fast.step_from(&s, 1000, &y).unwrap();
            let b = generic.step_from(&s, 1000, &y).unwrap();
            assert!(
                (a.q - b.q).amax() < 1e-14 && (a.v - b.v).amax() < 1e-12,
                "{a:?} {b:?}"
            );
        }
    }

    /// A paper-rig-like rig (docs/rig.md §9.3): noise, a delay of `delay` samples, amplifier
    /// gains != 1, a lag on joint 2, and either (`quantised`) encoders, filtered-difference
    /// velocities and a D/A converter on joint 1, or exact positions with an offset, a
    /// filtered difference on joint 1 and the exact velocity on joint 2.
    fn busy_rig(delay: f64, from: crate::rig::PositionSource, quantised: bool) -> Rig<2> {
        use crate::rig::VelocityEstimator;
        let mut rig = crate::testing::paper_rig();
        rig.delay_samples = delay;
        rig.noise_seed = 11;
        rig.metrics_from = from;
        for j in &mut rig.joints {
            j.noise_std_rad = 2e-5;
        }
        rig.joints[0].amplifier_gain = 0.93;
        rig.joints[1].amplifier_gain = 1.07;
        rig.joints[1].lag_time_constant_s = 1e-3;
        if quantised {
            rig.joints[0].dac_bits = Some(16);
        } else {
            for j in &mut rig.joints {
                j.encoder = None;
                j.offset_rad = 1e-3;
            }
            rig.joints[1].velocity = VelocityEstimator::Exact {};
        }
        rig
    }

    #[test]
    fn two_link_rig_fast_path_agrees_with_the_generic_rig_loop() {
        // The specialised rig loop changes only the rounding of the stage sines and cosines;
        // every rig effect, controller periods of one and two steps, both position sources.
        // The paper rig's plant (joint-1 Coulomb 17.925 N m). Quantisers are discontinuous:
        // while the law sees the same counts in both loops, their commands are equal and the
        // true states' rounding differences evolve open loop, growing until one flips an
        // encoder count (after 5 to 9 s here); from then on the runs differ by whole
        // counts. The quantised rigs are therefore compared over the first 3 s.
        use crate::rig::PositionSource;
        for (period, delay, from, quantised) in [
            (2.5e-3, 1.0, PositionSource::Measured, true),
            (2.5e-3, 0.0, PositionSource::True, true),
            (5e-3, 0.5, PositionSource::Measured, true),
            (2.5e-3, 1.0, PositionSource::True, false),
            (2.5e-3, 0.0, PositionSource::Measured, false),
            (5e-3, 0.5, PositionSource::Measured, false),
        ] {
            let mut p = TwoLinkParams::paper();
            p.fc[0] = 17.925;
            let cfg = SimConfig {
                mode: ControllerMode::Sampled { period },
                duration: if quantised { 3.0 } else { 10.0 },
                steady_state_start: if quantised { 1.5 } else { 5.0 },
                ..SimConfig::paper()
            };
            fn mk<P: RobotModel<2>>(plant: P, cfg: &SimConfig<2>, rig: Rig<2>) -> SimPlan<P, 2> {
                SimPlan::new(
                    plant,
                    Box::new(arm(true)),
                    Box::new(ExpSine::paper()),
                    cfg.clone(),
                )
                .unwrap()
                .with_rig(rig)
                .unwrap()
            }
            let fast = mk(
                TwoLinkArm::new(p.clone()),
                &cfg,
                busy_rig(delay, from, quantised),
            );
            let generic = mk(
                Generic(TwoLinkArm::new(p.clone())),
                &cfg,
                busy_rig(delay, from, quantised),
            );
            assert!(fast.rig_two_link().is_some());
            assert!(generic.rig_two_link().is_none());
            let pd = crate::testing::rig_pd();
            let s = paper_sfc();
            for c in [&pd as &dyn Controller<2>, &s] {
                let a = fast.metrics(c).unwrap();
                let b = generic.metrics(c).unwrap();
                close(&a, &b, 1e-11);
                for (x, y) in a.joints.iter().zip(&b.joints) {
                    let (p, q) = (
                        x.rms_torque_increment_nm.unwrap(),
                        y.rms_torque_increment_nm.unwrap(),
                    );
                    assert!(p > 0.0 && (p - q).abs() <= 1e-11 * p, "{p} vs {q}");
                }
                // The log too: measured positions, applied torques.
                let (ra, rb) = (fast.run(c).unwrap(), generic.run(c).unwrap());
                assert_eq!(ra.metrics, a);
                for k in 0..ra.log.q.len() {
                    assert!((ra.log.q[k] - rb.log.q[k]).amax() < 1e-9, "k {k}");
                    assert!((ra.log.tau[k] - rb.log.tau[k]).amax() < 1e-7, "k {k}");
                }
            }
        }
    }

    #[test]
    fn clip_and_coulomb_helpers() {
        assert_eq!(clip(3.0, 2.0), 2.0);
        assert_eq!(clip(-3.0, 2.0), -2.0);
        assert_eq!(clip(1.5, 2.0), 1.5);
        assert!(clip(f64::NAN, 2.0).is_nan());
        assert_eq!(clip(1e300, f64::INFINITY), 1e300);
        for v in [-2.0, -1e-300, -0.0, 0.0, 1e-300, 3.0] {
            assert_eq!(robot::model::coulomb_term(1.734, v), 1.734 * sgn(v));
        }
    }
}
