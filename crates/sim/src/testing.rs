//! Fixtures shared by this crate's unit tests, integration tests and benches: the paper's
//! scenario, controllers and rig (docs/model.md §1.1, docs/trajectory.md §2,
//! docs/paper-values.md §6, docs/rig.md §9.3), serial-chain plans and laws, test-only
//! models and laws, and the bitwise comparison of batch results. Not part of the API.

use crate::rig::{Encoder, Rounding, VelocityEstimator};
use crate::{Controller, ControllerMode, IntegratorKind, Metrics, PdFf, Rig, SfcFf};
use crate::{SimConfig, SimError, SimPlan};
use robot::{
    ChainParams, DhConvention, ExpSine, ExpSineJoint, LinkParams, Matrix, RobotModel, SerialChain,
    TwoLinkArm, TwoLinkParams, Vector,
};

/// The paper's scenario; `coulomb` switches Coulomb friction in the plant.
pub fn paper_plan(coulomb: bool) -> SimPlan<TwoLinkArm, 2> {
    plan_with(coulomb, SimConfig::paper()).expect("paper scenario")
}

/// The paper's arm and trajectory under `cfg`; `coulomb` switches Coulomb friction in the
/// plant (the controller model is the paper's arm either way).
pub fn plan_with(coulomb: bool, cfg: SimConfig<2>) -> Result<SimPlan<TwoLinkArm, 2>, SimError> {
    let p = TwoLinkParams::paper();
    let plant = TwoLinkArm::new(if coulomb {
        p.clone()
    } else {
        p.clone().without_coulomb()
    });
    SimPlan::new(
        plant,
        Box::new(TwoLinkArm::new(p)),
        Box::new(ExpSine::paper()),
        cfg,
    )
}

/// A trapezoidal product SFC with the paper's rule table, supports `x1`, `x2` and
/// singletons `y`.
pub fn sfc(x1: [f64; 3], x2: [f64; 3], y: [f64; 2]) -> sfc::Sfc {
    sfc::Sfc::new(sfc::SfcSpec {
        family: sfc::Family::Trapezoidal,
        inference: sfc::Inference::Product,
        x1_supports: x1.to_vec(),
        x2_supports: x2.to_vec(),
        singletons: y.to_vec(),
        rules: sfc::paper_rule_table(),
    })
    .expect("paper SFC")
}

/// The paper's GA-tuned SFC+ff (docs/paper-values.md §6) with every support and singleton
/// multiplied by `s` (s = 1: the paper's values exactly).
pub fn scaled_sfc(s: f64) -> SfcFf<2> {
    let m = |a: [f64; 3]| a.map(|x| x * s);
    SfcFf::new([
        sfc(
            m([6.518, 53.77, 125.5]),
            m([122.2, 138.5, 871.8]),
            [82.29 * s, 204.5 * s],
        ),
        sfc(
            m([5.982, 36.67, 163.5]),
            m([153.8, 318.7, 1016.0]),
            [15.0 * s, 180.0 * s],
        ),
    ])
}

/// The paper's GA-tuned SFC+ff (docs/paper-values.md §6).
pub fn paper_sfc() -> SfcFf<2> {
    scaled_sfc(1.0)
}

/// The paper's GA-tuned PD+ff (docs/paper-values.md §6).
pub fn paper_pd() -> PdFf<2> {
    PdFf::new(
        Vector::<2>::new(70.7137, 9.5283),
        Vector::<2>::new(16.1162, 4.377),
    )
}

/// A PD+ff law that tracks on the paper rig (a stiffer joint 2 than [`paper_pd`]).
pub fn rig_pd() -> PdFf<2> {
    PdFf::new(
        Vector::<2>::new(70.7137, 41.7283),
        Vector::<2>::new(11.1162, 4.377),
    )
}

/// The rig of fixtures/paper-rig/scenario.json (docs/rig.md §9.3): encoders of 1,024,000 and
/// 655,360 counts per revolution (floor), filtered-difference velocities with w_c = 200
/// rad/s, no delay, metrics from the measured positions.
pub fn paper_rig() -> Rig<2> {
    let mut rig = Rig::<2>::default();
    for (j, counts) in rig.joints.iter_mut().zip([1_024_000, 655_360]) {
        j.encoder = Some(Encoder {
            counts_per_rev: counts,
            rounding: Rounding::Floor,
        });
        j.velocity = VelocityEstimator::FilteredDifference {
            cutoff_rad_s: 200.0,
        };
    }
    rig
}

/// The paper rig's scenario (fixtures/paper-rig/scenario.json) with `rig`: the paper's arm
/// with joint-1 Coulomb 17.925 N m, the nominal model for the feedforward, the paper's
/// trajectory and protocol with the controller sampled every `period` s (fixtures/paper-rig:
/// 2.5 ms, one step).
pub fn rig_plan(period: f64, rig: Rig<2>) -> SimPlan<TwoLinkArm, 2> {
    let mut p = TwoLinkParams::paper();
    p.fc[0] = 17.925;
    SimPlan::new(
        TwoLinkArm::new(p),
        Box::new(TwoLinkArm::new(TwoLinkParams::paper())),
        Box::new(ExpSine::paper()),
        SimConfig {
            mode: ControllerMode::Sampled { period },
            ..SimConfig::paper()
        },
    )
    .and_then(|plan| plan.with_rig(rig))
    .expect("paper rig scenario")
}

/// The paper's protocol (docs/simulation.md §7) with the adaptive Dormand-Prince 4(5)
/// integrator at tolerances `rtol`, `atol` and smallest step `h_min` (s).
pub fn dp45(rtol: f64, atol: f64, h_min: f64) -> SimConfig<2> {
    SimConfig {
        integrator: IntegratorKind::Dp45 { rtol, atol, h_min },
        ..SimConfig::paper()
    }
}

/// A 2-DOF model of constant gravity torques `g` (N m) and nothing else (no inertia,
/// Coriolis or friction), so its feedforward `M qdd + C qd + g + friction` is `g`.
pub struct ConstantGravity(pub [f64; 2]);

impl RobotModel<2> for ConstantGravity {
    fn mass_matrix(&self, _: &Vector<2>) -> Matrix<2> {
        Matrix::<2>::zeros()
    }
    fn coriolis_matrix(&self, _: &Vector<2>, _: &Vector<2>) -> Matrix<2> {
        Matrix::<2>::zeros()
    }
    fn coriolis_times_qd(&self, _: &Vector<2>, _: &Vector<2>) -> Vector<2> {
        Vector::<2>::zeros()
    }
    fn gravity(&self, _: &Vector<2>) -> Vector<2> {
        Vector::<2>::from(self.0)
    }
    fn viscous(&self) -> Vector<2> {
        Vector::<2>::zeros()
    }
    fn coulomb(&self) -> Vector<2> {
        Vector::<2>::zeros()
    }
}

/// A PD law that turns NaN once joint 1's error falls below the threshold `.0` (rad).
pub struct Blows(pub f64);

impl Controller<2> for Blows {
    fn feedback(&self, e: &Vector<2>, ed: &Vector<2>) -> Vector<2> {
        if e[0].abs() < self.0 {
            Vector::<2>::new(f64::NAN, 0.0)
        } else {
            Vector::<2>::new(100.0 * e[0] + 20.0 * ed[0], 20.0 * e[1] + 5.0 * ed[1])
        }
    }
}

/// Nine PD+ff laws for the lockstep's divergence tests: `good` at lanes 0, 3, 5 and 7, a
/// stiff law (kp = (700, 90), kv = (60, 10)) at lanes 2, 4 and 8, and at lanes 1 and 6 a law
/// with a NaN gain, whose NaN commands make its lanes diverge as soon as they are applied.
pub fn diverging_pd_mix(good: &PdFf<2>) -> Vec<PdFf<2>> {
    let stiff = PdFf::new(Vector::<2>::new(700.0, 90.0), Vector::<2>::new(60.0, 10.0));
    let nan = nan_pd();
    [good, &nan, &stiff, good, &stiff, good, &nan, good, &stiff]
        .map(Clone::clone)
        .to_vec()
}

/// The scalar metrics of the laws `cs` of [`diverging_pd_mix`] on `plan`, after asserting
/// that the NaN law diverges and the good and stiff laws finish.
pub fn diverging_mix_metrics<P: RobotModel<2>>(
    plan: &SimPlan<P, 2>,
    cs: &[&PdFf<2>],
) -> Vec<Result<Metrics<2>, SimError>> {
    let scalar: Vec<_> = cs.iter().map(|c| plan.metrics(*c)).collect();
    assert!(
        matches!(scalar[1], Err(SimError::Diverged { .. })),
        "{:?}",
        scalar[1]
    );
    assert!(scalar[0].is_ok() && scalar[2].is_ok());
    scalar
}

/// The PD+ff law with a NaN gain of [`diverging_pd_mix`].
pub fn nan_pd() -> PdFf<2> {
    PdFf::new(Vector::<2>::new(f64::NAN, 9.5), Vector::<2>::new(16.0, 4.0))
}

/// Asserts that the results `a` and `b` are equal candidate by candidate, bitwise
/// (`PartialEq` of f64; NaN never occurs in finished metrics); `what` names the comparison.
pub fn assert_same<const N: usize>(
    a: &[Result<Metrics<N>, SimError>],
    b: &[Result<Metrics<N>, SimError>],
    what: &str,
) {
    assert_eq!(a.len(), b.len(), "{what}");
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert_eq!(x, y, "{what}: candidate {i}");
    }
}

/// A chain of the links `links(i)`, i < `n`, in `convention`, base z up (gravity -9.81
/// m/s^2 along z).
pub fn chain_params(
    convention: DhConvention,
    n: usize,
    links: impl Fn(usize) -> LinkParams,
) -> ChainParams {
    ChainParams {
        convention,
        gravity_m_s2: [0.0, 0.0, -9.81],
        links: (0..n).map(links).collect(),
    }
}

/// The parts the synthetic links share: a geared motor of 1e-4 kg m^2, joint limits of
/// +-3 rad, no URDF origin; every other field zero (the callers set them).
pub fn geared_link() -> LinkParams {
    LinkParams {
        a_m: 0.0,
        alpha_rad: 0.0,
        d_m: 0.0,
        theta_offset_rad: 0.0,
        mass_kg: 0.0,
        com_m: [0.0; 3],
        inertia_kg_m2: [0.0; 6],
        motor_inertia_kg_m2: 1e-4,
        gear_ratio: 0.0,
        viscous_friction_nm_s_rad: 0.0,
        coulomb_friction_nm: 0.0,
        torque_limit_nm: 0.0,
        joint_limits_rad: [-3.0, 3.0],
        joint_origin: None,
    }
}

/// A serial-chain plan whose controller model is the plant: exp-sine on every joint (a = 0,
/// b = 0.3, c = 0.2, d = 2, w = `w(i)` rad/s on joint i), DP5 at 2.5 ms over `duration` s
/// with the steady state from `duration / 2`, a continuous controller, torque limits `lim`
/// (N m), starting at rest at `q0` rad on every joint.
pub fn chain_plan<const N: usize>(
    chain: SerialChain<N>,
    w: impl Fn(usize) -> f64,
    duration: f64,
    lim: Vector<N>,
    q0: f64,
) -> SimPlan<SerialChain<N>, N> {
    chain_plan_on(chain.clone(), chain, w, duration, lim, q0)
}

/// [`chain_plan`] with the plant `plant` and the feedforward computed from `model` (a plant
/// variant under a nominal controller model).
pub fn chain_plan_on<const N: usize>(
    plant: SerialChain<N>,
    model: SerialChain<N>,
    w: impl Fn(usize) -> f64,
    duration: f64,
    lim: Vector<N>,
    q0: f64,
) -> SimPlan<SerialChain<N>, N> {
    chain_plan_mode(
        plant,
        model,
        w,
        duration,
        lim,
        q0,
        ControllerMode::Continuous,
    )
}

/// [`chain_plan_on`] (`plant` under `model`'s feedforward, frequencies 1.5 + 0.25 i rad/s,
/// q0 0.1 rad) with the controller sampled every `period` s and `rig` between the law and
/// the arm (docs/rig.md §9.3).
pub fn chain_rig_plan<const N: usize>(
    (plant, model): (SerialChain<N>, SerialChain<N>),
    duration: f64,
    lim: Vector<N>,
    period: f64,
    rig: Rig<N>,
) -> SimPlan<SerialChain<N>, N> {
    let w = |i: usize| 1.5 + 0.25 * i as f64;
    let mode = ControllerMode::Sampled { period };
    chain_plan_mode(plant, model, w, duration, lim, 0.1, mode)
        .with_rig(rig)
        .expect("chain rig plan")
}

fn chain_plan_mode<const N: usize>(
    plant: SerialChain<N>,
    model: SerialChain<N>,
    w: impl Fn(usize) -> f64,
    duration: f64,
    lim: Vector<N>,
    q0: f64,
    mode: ControllerMode,
) -> SimPlan<SerialChain<N>, N> {
    let joints = std::array::from_fn(|i| ExpSineJoint {
        a: 0.0,
        b: 0.3,
        c: 0.2,
        d: 2.0,
        w: w(i),
    });
    let config = SimConfig {
        duration,
        step: 2.5e-3,
        integrator: IntegratorKind::Dp5,
        mode,
        torque_limits: lim,
        steady_state_start: duration / 2.0,
        q0: Vector::<N>::repeat(q0),
        qd0: Vector::<N>::zeros(),
    };
    SimPlan::new(plant, Box::new(model), Box::new(ExpSine { joints }), config).expect("plan")
}

/// `n` SFC+ff laws of the paper's trapezoidal form for N joints: candidate c, joint j has
/// supports (2, 8, 20) t and (20, 60, 200) t and singletons (40, 120) t with
/// t = (0.5 + 0.11 c) / (1 + 0.3 j).
pub fn chain_sfcs<const N: usize>(n: usize) -> Vec<SfcFf<N>> {
    (0..n)
        .map(|c| {
            let s = 0.5 + 0.11 * c as f64;
            SfcFf::new(std::array::from_fn(|j| {
                let t = s / (1.0 + 0.3 * j as f64);
                sfc(
                    [2.0 * t, 8.0 * t, 20.0 * t],
                    [20.0 * t, 60.0 * t, 200.0 * t],
                    [40.0 * t, 120.0 * t],
                )
            }))
        })
        .collect()
}
