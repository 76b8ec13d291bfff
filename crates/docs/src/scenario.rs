//! The scenario document `sfc-tune/scenario@1`: the plant (docs/model.md §1), the controller's nominal
//! model used by the feedforward (docs/control-laws.md §3), actuator limits, the desired trajectory (docs/trajectory.md §2),
//! the initial state and the simulation protocol (docs/simulation.md §7).

use crate::parse::{
    canonical_digest, finite, non_negative, parse_object, parse_typed, positive, read_file,
};
use crate::DocError;
use robot::quintic::{Quintic, QuinticJoint};
use robot::{
    ChainParams, ExpSine, ExpSineJoint, RobotModel, SerialChain, Trajectory, TwoLinkArm,
    TwoLinkParams, Vector,
};
use serde::{Deserialize, Serialize};
use sim::rig::PositionSource;
use sim::{ControllerMode, IntegratorKind, JointRig, Rig, SimConfig, SimError, SimPlan};
use std::path::Path;

/// Format tag of scenario documents.
pub const SCENARIO_FORMAT: &str = "sfc-tune/scenario@1";

use crate::anyplan::{AnyPlan, MAX_DOF};

/// A scenario document as written on disk (all fields required unless noted).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ScenarioDoc {
    /// Must be [`SCENARIO_FORMAT`].
    pub format: String,
    /// Short human-readable name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The simulated arm (the "real" one: may include Coulomb friction, other masses).
    pub plant: PlantDoc,
    /// The controller's nominal model, used for the feedforward of (11)/(16); its Coulomb
    /// friction, if given, is ignored (the controller never knows Fc, docs/model.md §1).
    pub controller_model: ModelDoc,
    /// Actuator limits |tau_i| <= limit_i, N m; the applied torque is saturated to them. A
    /// `"urdf"` plant may leave it out (or empty): its joints' `effort` limits are used.
    #[serde(default)]
    pub torque_limits_nm: Vec<f64>,
    /// Desired trajectory.
    pub trajectory: TrajectoryDoc,
    /// State at t = 0.
    pub initial_state: InitialStateDoc,
    /// Simulation protocol.
    pub simulation: SimulationDoc,
    /// Sensing, actuation and friction between the sampled law and the arm
    /// (docs/rig.md §9.3); absent: an ideal rig (the law reads the true state, the arm gets
    /// the saturated command).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rig: Option<RigDoc>,
}

/// The `rig` section of a scenario (docs/rig.md §9.3); every field optional.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RigDoc {
    /// Delay between sampling and applying a command, in controller samples (default 0);
    /// `delay_samples x period_s` must be a whole number of integration steps.
    #[serde(default)]
    pub delay_samples: f64,
    /// Seed of the position-noise generator (default 0).
    #[serde(default)]
    pub noise_seed: u64,
    /// Positions the metrics use: `"measured"` (the default, as the rig logs them) or
    /// `"true"`.
    #[serde(default)]
    pub metrics_from: PositionSource,
    /// One entry per joint (all fields optional: encoder, offset_rad, noise_std_rad,
    /// velocity, dac_bits, amplifier_gain, lag_time_constant_s, friction). A joint with a
    /// `friction` law loses the plant's own Coulomb level: the law replaces it.
    pub joints: Vec<JointRig>,
}

/// The plant: a model plus the Coulomb on/off switch.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PlantDoc {
    /// Model kind: `"two_link_arm"` (docs/model.md §1.1, closed form; needs `params`) or
    /// `"serial_chain"` (n revolute joints from DH parameters, n = 1..=7; needs `chain`).
    pub model: String,
    /// Physical parameters of the `two_link_arm`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub params: Option<ArmParamsDoc>,
    /// The `serial_chain`, embedded (so the scenario's digest covers it). For `"urdf"` it is
    /// filled from the URDF when the scenario loads.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chain: Option<ChainDoc>,
    /// The `"urdf"` model's source: the serial chain between two links of a URDF robot
    /// (docs/model.md §1.4).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub urdf: Option<UrdfDoc>,
    /// Whether the plant has Coulomb friction Fc sgn(q') (2).
    pub coulomb_friction: bool,
}

/// The chain of a URDF robot between `base_link` and `tip_link` (docs/model.md §1.4). Give
/// the URDF as `path` (relative to the scenario's folder) or as `text`; the scenario's digest
/// covers the URDF's text either way.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct UrdfDoc {
    /// The URDF file, relative to the scenario's folder.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub path: Option<String>,
    /// The URDF text itself.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub text: Option<String>,
    /// The fixed link the chain starts from.
    pub base_link: String,
    /// The last link of the chain.
    pub tip_link: String,
    /// Gravitational acceleration in the base link's frame, m/s^2 (default `[0, 0, -9.81]`:
    /// z up, as URDF robots usually are).
    #[serde(default = "default_gravity")]
    pub gravity_m_s2: [f64; 3],
}

fn default_gravity() -> [f64; 3] {
    [0.0, 0.0, -9.81]
}

impl PlantDoc {
    /// The plant's Coulomb level(s) of joint `j`, N m: the `two_link_arm`'s entry of
    /// `params.coulomb_friction_nm`, then the `serial_chain`'s link (whichever exist).
    pub(crate) fn coulomb_nm_mut(&mut self, j: usize) -> impl Iterator<Item = &mut f64> {
        let arm = self
            .params
            .as_mut()
            .and_then(|p| p.coulomb_friction_nm.as_mut())
            .and_then(|fc| fc.get_mut(j));
        let link = self.chain.as_mut().and_then(|c| c.links.get_mut(j));
        arm.into_iter()
            .chain(link.map(|l| &mut l.coulomb_friction_nm))
    }
}

/// A nominal model (no switches).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ModelDoc {
    /// Model kind: `"two_link_arm"` (needs `params`) or `"serial_chain"` (needs `chain`).
    pub model: String,
    /// Physical parameters of the `two_link_arm`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub params: Option<ArmParamsDoc>,
    /// The `serial_chain` (its Coulomb friction and torque limits are ignored).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chain: Option<ChainDoc>,
    /// The `"urdf"` model's source (docs/model.md §1.4).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub urdf: Option<UrdfDoc>,
}

/// A serial chain of revolute joints in a scenario: exactly `robot::ChainParams` (the format
/// of `fixtures/puma560/arm.json`), so the document and the model cannot drift apart.
pub type ChainDoc = ChainParams;

/// Parameters of the 2-DOF arm of docs/model.md §1.1, with units in the names.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct ArmParamsDoc {
    pub l1_m: f64,
    pub l2_m: f64,
    pub lc1_m: f64,
    pub lc2_m: f64,
    pub m1_kg: f64,
    pub m2_kg: f64,
    pub i1_kg_m2: f64,
    pub i2_kg_m2: f64,
    pub g_m_s2: f64,
    pub viscous_friction_nm_s_rad: [f64; 2],
    /// Coulomb friction levels, N m; optional (zero) in a nominal model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coulomb_friction_nm: Option<[f64; 2]>,
}

/// Desired trajectory.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, tag = "kind", rename_all = "snake_case")]
pub enum TrajectoryDoc {
    /// The exp-sine family (111)-(112), one set of parameters per joint.
    ExpSine {
        /// Per-joint parameters.
        joints: Vec<TrajectoryJointDoc>,
    },
    /// Quintic point-to-point moves (`robot::quintic`): q0 -> qf over [t0, tf] with zero
    /// velocity and acceleration at both ends, q0 held before t0 and qf after tf.
    Quintic {
        /// Per-joint moves.
        joints: Vec<QuinticJointDoc>,
    },
}

impl TrajectoryDoc {
    /// Number of joints the trajectory describes.
    pub fn joints(&self) -> usize {
        match self {
            TrajectoryDoc::ExpSine { joints } => joints.len(),
            TrajectoryDoc::Quintic { joints } => joints.len(),
        }
    }
}

/// One joint's quintic move.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct QuinticJointDoc {
    pub q0_rad: f64,
    pub qf_rad: f64,
    pub t0_s: f64,
    /// > t0_s.
    pub tf_s: f64,
}

/// qd(t) = a + b (1 - e^{-d t^3}) + c (1 - e^{-d t^3}) sin(w t)   (111)-(112).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct TrajectoryJointDoc {
    pub a_rad: f64,
    pub b_rad: f64,
    pub c_rad: f64,
    pub d_per_s3: f64,
    pub w_rad_s: f64,
}

/// Initial state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct InitialStateDoc {
    /// q(0), rad.
    pub q_rad: Vec<f64>,
    /// q'(0), rad/s.
    pub qd_rad_s: Vec<f64>,
}

/// Simulation protocol (docs/simulation.md §7).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SimulationDoc {
    /// Simulated time T, s; samples at t_k = k step, k = 0..=T/step.
    pub duration_s: f64,
    /// Fixed step and sampling interval h, s.
    pub step_s: f64,
    /// Integrator.
    pub integrator: IntegratorDoc,
    /// Continuous or sampled (zero-order hold) controller.
    pub controller_mode: ModeDoc,
    /// Start of the "steady state" window of the metrics, s.
    pub steady_state_start_s: f64,
}

/// Integrator choice.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, tag = "kind", rename_all = "snake_case")]
pub enum IntegratorDoc {
    // The variants without settings are empty struct variants, not unit variants: serde
    // ignores every other field of an internally tagged unit variant, and
    // `{"kind": "dp5", "order": 4}` must be refused (issue 12).
    /// Fixed-step Dormand-Prince 5 ("ode5"), the paper's.
    Dp5 {},
    /// Classical fixed-step Runge-Kutta 4.
    Rk4 {},
    /// Adaptive Dormand-Prince 4(5) with error control (reference runs).
    Dp45 {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance.
        atol: f64,
        /// Smallest step before the run is abandoned, s.
        h_min_s: f64,
        /// Budget of accepted plus rejected steps over the whole run (default
        /// `sim::integrator::MAX_ADAPTIVE_STEPS`, 2,000,000).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        max_steps: Option<u64>,
    },
}

/// Controller evaluation mode.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, tag = "kind", rename_all = "snake_case")]
pub enum ModeDoc {
    // An empty struct variant, not a unit variant, so that another field beside `kind` is
    // refused (serde ignores them for a unit variant).
    /// Law evaluated at every integrator stage.
    Continuous {},
    /// Law evaluated every `period_s` and held (zero-order hold), like the real arm.
    Sampled {
        /// Controller period, s; an integer multiple of the step.
        period_s: f64,
    },
}

/// The parameters of a model as built (two-link closed form or DH chain).
#[derive(Clone, Debug, PartialEq)]
pub enum ModelParams {
    /// `two_link_arm`.
    TwoLink(TwoLinkParams),
    /// `serial_chain`.
    Chain(ChainParams),
}

/// A validated scenario with its simulation plan.
pub struct LoadedScenario {
    /// The document as read.
    pub doc: ScenarioDoc,
    /// Where it came from (file name or `<embedded paper scenario>`).
    pub source: String,
    /// SHA-256 of the canonical JSON (see [`canonical_digest`]).
    pub digest: String,
    /// The plant's parameters as simulated (Coulomb friction zeroed when switched off).
    pub plant_params: ModelParams,
    /// The controller's nominal model (no Coulomb friction): the feedforward's and the
    /// stability analysis's arm.
    pub controller_params: ModelParams,
    /// The precomputed simulation plan (dispatch with [`crate::with_plan!`]).
    pub plan: AnyPlan,
    /// Things that load but look wrong (a 450 m link): the CLI prints them on stderr.
    pub warnings: Vec<String>,
}

impl LoadedScenario {
    /// Number of joints n.
    pub fn dof(&self) -> usize {
        self.plan.dof()
    }

    /// Whether this is the embedded paper scenario (no `--scenario` was given).
    pub fn is_embedded(&self) -> bool {
        self.source == EMBEDDED_NAME
    }

    /// The sentence that follows a joint-count mismatch between a controller and this
    /// scenario's arm: which scenario was used, and for the embedded one how to pass another.
    pub fn arm_hint(&self) -> String {
        if self.is_embedded() {
            format!(
                "no --scenario was given, so the embedded paper scenario ({}-joint arm) was \
                 used: pass --scenario FILE with the controller's arm",
                self.dof()
            )
        } else {
            format!("the arm of {}", self.source)
        }
    }

    /// Name for reports: the document's name, else its source.
    pub fn display_name(&self) -> String {
        self.doc.name.clone().unwrap_or_else(|| self.source.clone())
    }
}

const EMBEDDED_NAME: &str = "<embedded paper scenario>";

/// Loads a scenario file, or the embedded paper scenario (with Coulomb friction) for `None`.
pub fn load_scenario(path: Option<&Path>) -> Result<LoadedScenario, DocError> {
    match path {
        Some(p) => {
            let text = read_file(p)?;
            LoadedScenario::parse(&text, &p.display().to_string())
        }
        None => LoadedScenario::parse(crate::fixtures::paper_scenario_text(), EMBEDDED_NAME),
    }
}

fn arm_params(
    source: &str,
    prefix: &str,
    p: &ArmParamsDoc,
    coulomb: bool,
) -> Result<TwoLinkParams, DocError> {
    let f = |name: &str| format!("{prefix}.params.{name}");
    let l1 = positive(source, &f("l1_m"), p.l1_m)?;
    let l2 = positive(source, &f("l2_m"), p.l2_m)?;
    let lc1 = non_negative(source, &f("lc1_m"), p.lc1_m)?;
    let lc2 = non_negative(source, &f("lc2_m"), p.lc2_m)?;
    let m1 = positive(source, &f("m1_kg"), p.m1_kg)?;
    let m2 = positive(source, &f("m2_kg"), p.m2_kg)?;
    let i1 = non_negative(source, &f("i1_kg_m2"), p.i1_kg_m2)?;
    let i2 = non_negative(source, &f("i2_kg_m2"), p.i2_kg_m2)?;
    let g = finite(source, &f("g_m_s2"), p.g_m_s2)?;
    let mut fv = [0.0; 2];
    for (j, x) in p.viscous_friction_nm_s_rad.iter().enumerate() {
        fv[j] = non_negative(
            source,
            &format!("{}[{j}]", f("viscous_friction_nm_s_rad")),
            *x,
        )?;
    }
    let mut fc = [0.0; 2];
    if let Some(c) = p.coulomb_friction_nm {
        for (j, x) in c.iter().enumerate() {
            fc[j] = non_negative(source, &format!("{}[{j}]", f("coulomb_friction_nm")), *x)?;
        }
    } else if coulomb {
        return Err(DocError::new(
            source,
            f("coulomb_friction_nm"),
            "required when plant.coulomb_friction is true",
        ));
    }
    if !coulomb {
        fc = [0.0; 2];
    }
    // M(q) must be positive definite for every q2: M22 > 0 and det M > 0. det M is a
    // quadratic in cos q2, so checking a fine grid of cos q2 in [-1, 1] plus its ends suffices
    // up to rounding.
    let m22 = m2 * lc2 * lc2 + i2;
    if m22 <= 0.0 {
        return Err(DocError::new(
            source,
            f("i2_kg_m2"),
            format!("M22 = m2 lc2^2 + I2 = {m22} must be positive (M(q) positive definite)"),
        ));
    }
    for k in 0..=64 {
        let c = -1.0 + 2.0 * k as f64 / 64.0;
        let m11 = m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * c) + i1 + i2;
        let m12 = m2 * (lc2 * lc2 + l1 * lc2 * c) + i2;
        let det = m11 * m22 - m12 * m12;
        if det <= 0.0 {
            return Err(DocError::new(
                source,
                f("i1_kg_m2"),
                format!("M(q) is not positive definite at cos q2 = {c}: det M = {det}"),
            ));
        }
    }
    Ok(TwoLinkParams {
        l1,
        l2,
        lc1,
        lc2,
        m1,
        m2,
        i1,
        i2,
        g,
        fv,
        fc,
    })
}

fn check_len(source: &str, field: &str, len: usize, n: usize, what: &str) -> Result<(), DocError> {
    if len != n {
        return Err(DocError::new(
            source,
            field,
            format!("must have one {what} per joint ({n}), got {len}"),
        ));
    }
    Ok(())
}

/// Validates an embedded chain (`prefix` = "plant" or "controller_model") and builds it;
/// Coulomb friction is zeroed unless `coulomb`.
fn chain<const N: usize>(
    source: &str,
    prefix: &str,
    c: &ChainDoc,
    coulomb: bool,
) -> Result<(SerialChain<N>, ChainParams), DocError> {
    let mut params = c.clone();
    if !coulomb {
        for l in &mut params.links {
            l.coulomb_friction_nm = 0.0;
        }
    }
    let chain = SerialChain::<N>::new(params.clone()).map_err(|e| {
        let field = match (e.link(), &e) {
            (Some(k), _) => format!("{prefix}.chain.links[{k}].{}", e.field()),
            (None, robot::ChainError::Gravity { .. }) => format!("{prefix}.chain.gravity_m_s2"),
            _ => format!("{prefix}.chain.links"),
        };
        DocError::new(source, field, e.to_string())
    })?;
    Ok((chain, params))
}

fn chain_dof(source: &str, prefix: &str, c: &ChainDoc) -> Result<usize, DocError> {
    let n = c.links.len();
    if !(1..=MAX_DOF).contains(&n) {
        return Err(DocError::new(
            source,
            format!("{prefix}.chain.links"),
            format!("a serial_chain needs 1 to {MAX_DOF} links, got {n}"),
        ));
    }
    Ok(n)
}

/// For a `"urdf"` model: reads the URDF (`path` relative to the folder of `source`, or
/// `text`), builds the chain between its base and tip links into `chain`, and puts the URDF
/// text into `value` (`PREFIX.urdf.text`) so that the scenario's digest covers it. Other
/// models must not have a `urdf` section.
fn resolve_urdf(
    source: &str,
    prefix: &str,
    model: &str,
    urdf: &Option<UrdfDoc>,
    chain: &mut Option<ChainDoc>,
    value: &mut serde_json::Value,
) -> Result<(), DocError> {
    let Some(u) = urdf else {
        if model == "urdf" {
            return Err(DocError::new(
                source,
                format!("{prefix}.urdf"),
                "required for model \"urdf\"",
            ));
        }
        return Ok(());
    };
    if model != "urdf" {
        return Err(DocError::new(
            source,
            format!("{prefix}.urdf"),
            format!("not allowed for model \"{model}\""),
        ));
    }
    if chain.is_some() {
        return Err(DocError::new(
            source,
            format!("{prefix}.chain"),
            "not allowed for model \"urdf\" (the chain comes from the URDF)",
        ));
    }
    let text = match (&u.path, &u.text) {
        (Some(_), Some(_)) | (None, None) => {
            return Err(DocError::new(
                source,
                format!("{prefix}.urdf"),
                "give exactly one of path and text",
            ))
        }
        (None, Some(t)) => t.clone(),
        (Some(p), None) => {
            let base = Path::new(source).parent().unwrap_or(Path::new(""));
            let file = base.join(p);
            sfc_json::read_document(&file).map_err(|e| {
                DocError::new(
                    source,
                    format!("{prefix}.urdf.path"),
                    format!("cannot read {}: {e}", file.display()),
                )
            })?
        }
    };
    let params = robot::urdf::chain_from_urdf(&text, &u.base_link, &u.tip_link, u.gravity_m_s2)
        .map_err(|e| {
            let field = match &e {
                robot::urdf::UrdfError::NoLink { field, .. } => format!("{prefix}.urdf.{field}"),
                robot::urdf::UrdfError::NotBelow { .. } => format!("{prefix}.urdf.tip_link"),
                _ => format!("{prefix}.urdf"),
            };
            DocError::new(source, field, e.to_string())
        })?;
    if let Some(obj) = value
        .get_mut(prefix)
        .and_then(|v| v.get_mut("urdf"))
        .and_then(|v| v.as_object_mut())
    {
        obj.remove("path");
        obj.insert("text".into(), text.into());
    }
    *chain = Some(params);
    Ok(())
}

/// The model part of a plant or controller model: (kind, two-link params, chain).
fn model_part<'a>(
    source: &str,
    prefix: &str,
    model: &str,
    params: &'a Option<ArmParamsDoc>,
    chain: &'a Option<ChainDoc>,
) -> Result<Result<&'a ArmParamsDoc, &'a ChainDoc>, DocError> {
    match model {
        "two_link_arm" => {
            if chain.is_some() {
                return Err(DocError::new(
                    source,
                    format!("{prefix}.chain"),
                    "not allowed for model \"two_link_arm\" (use params)",
                ));
            }
            params.as_ref().map(Ok).ok_or_else(|| {
                DocError::new(
                    source,
                    format!("{prefix}.params"),
                    "required for model \"two_link_arm\"",
                )
            })
        }
        "serial_chain" | "urdf" => {
            if params.is_some() {
                return Err(DocError::new(
                    source,
                    format!("{prefix}.params"),
                    "not allowed for model \"serial_chain\" (use chain)",
                ));
            }
            chain.as_ref().map(Err).ok_or_else(|| {
                DocError::new(
                    source,
                    format!("{prefix}.chain"),
                    "required for model \"serial_chain\"",
                )
            })
        }
        other => Err(DocError::new(
            source,
            format!("{prefix}.model"),
            format!(
                "unknown model \"{other}\"; supported: \"two_link_arm\", \"serial_chain\", \"urdf\""
            ),
        )),
    }
}

fn trajectory<const N: usize>(
    source: &str,
    t: &TrajectoryDoc,
) -> Result<Box<dyn Trajectory<N>>, DocError> {
    Ok(match t {
        TrajectoryDoc::ExpSine { joints } => {
            let mut tj = [ExpSineJoint {
                a: 0.0,
                b: 0.0,
                c: 0.0,
                d: 0.0,
                w: 0.0,
            }; N];
            for (j, p) in joints.iter().enumerate() {
                let f = |n: &str| format!("trajectory.joints[{j}].{n}");
                tj[j] = ExpSineJoint {
                    a: finite(source, &f("a_rad"), p.a_rad)?,
                    b: finite(source, &f("b_rad"), p.b_rad)?,
                    c: finite(source, &f("c_rad"), p.c_rad)?,
                    d: non_negative(source, &f("d_per_s3"), p.d_per_s3)?,
                    w: finite(source, &f("w_rad_s"), p.w_rad_s)?,
                };
            }
            Box::new(ExpSine { joints: tj })
        }
        TrajectoryDoc::Quintic { joints } => {
            let mut tj = [QuinticJoint {
                q0: 0.0,
                qf: 0.0,
                t0: 0.0,
                tf: 1.0,
            }; N];
            for (j, p) in joints.iter().enumerate() {
                let f = |n: &str| format!("trajectory.joints[{j}].{n}");
                let t0 = finite(source, &f("t0_s"), p.t0_s)?;
                let tf = finite(source, &f("tf_s"), p.tf_s)?;
                if tf <= t0 {
                    return Err(DocError::new(
                        source,
                        f("tf_s"),
                        format!("the move must end after it starts: tf_s = {tf} <= t0_s = {t0}"),
                    ));
                }
                tj[j] = QuinticJoint {
                    q0: finite(source, &f("q0_rad"), p.q0_rad)?,
                    qf: finite(source, &f("qf_rad"), p.qf_rad)?,
                    t0,
                    tf,
                };
            }
            Box::new(Quintic { joints: tj })
        }
    })
}

/// The nominal model of the controller for an `N`-joint plant (Coulomb friction dropped).
fn controller_model<const N: usize>(
    source: &str,
    m: &ModelDoc,
) -> Result<(Box<dyn RobotModel<N>>, ModelParams), DocError> {
    let part = model_part(source, "controller_model", &m.model, &m.params, &m.chain)?;
    let n = match part {
        Ok(_) => 2,
        Err(c) => chain_dof(source, "controller_model", c)?,
    };
    if n != N {
        return Err(DocError::new(
            source,
            "controller_model",
            format!("the controller's model has {n} joints, the plant has {N}"),
        ));
    }
    match part {
        Ok(p) => {
            let params = arm_params(source, "controller_model", p, false)?;
            // N == 2 here; build through the trait object of the right size.
            let arm: Box<dyn RobotModel<2>> = Box::new(TwoLinkArm::new(params.clone()));
            let any: Box<dyn std::any::Any> = Box::new(arm);
            let boxed = any
                .downcast::<Box<dyn RobotModel<N>>>()
                .unwrap_or_else(|_| unreachable!("N == 2 checked"));
            Ok((*boxed, ModelParams::TwoLink(params)))
        }
        Err(c) => {
            let (chain, params) = chain::<N>(source, "controller_model", c, false)?;
            Ok((Box::new(chain), ModelParams::Chain(params)))
        }
    }
}

fn sim_config<const N: usize>(source: &str, doc: &ScenarioDoc) -> Result<SimConfig<N>, DocError> {
    let mut limits = [0.0; N];
    for (j, l) in doc.torque_limits_nm.iter().enumerate() {
        limits[j] = positive(source, &format!("torque_limits_nm[{j}]"), *l)?;
    }
    let mut q0 = [0.0; N];
    let mut qd0 = [0.0; N];
    for j in 0..N {
        q0[j] = finite(
            source,
            &format!("initial_state.q_rad[{j}]"),
            doc.initial_state.q_rad[j],
        )?;
        qd0[j] = finite(
            source,
            &format!("initial_state.qd_rad_s[{j}]"),
            doc.initial_state.qd_rad_s[j],
        )?;
    }
    let s = &doc.simulation;
    let step = positive(source, "simulation.step_s", s.step_s)?;
    let duration = positive(source, "simulation.duration_s", s.duration_s).map_err(|e| {
        DocError::new(
            source,
            "simulation.duration_s",
            format!(
                "{}: the end time must be after the start time t = 0",
                e.message
            ),
        )
    })?;
    if step > duration {
        return Err(DocError::new(
            source,
            "simulation.step_s",
            format!("step {step} s is longer than the duration {duration} s"),
        ));
    }
    let ss = finite(
        source,
        "simulation.steady_state_start_s",
        s.steady_state_start_s,
    )?;
    if !(0.0..=duration).contains(&ss) {
        return Err(DocError::new(
            source,
            "simulation.steady_state_start_s",
            format!("must lie in [0, duration_s = {duration}], got {ss}"),
        ));
    }
    let integrator = match s.integrator {
        IntegratorDoc::Dp5 {} => IntegratorKind::Dp5,
        IntegratorDoc::Rk4 {} => IntegratorKind::Rk4,
        IntegratorDoc::Dp45 {
            rtol,
            atol,
            h_min_s,
            ..
        } => IntegratorKind::Dp45 {
            rtol: positive(source, "simulation.integrator.rtol", rtol)?,
            atol: positive(source, "simulation.integrator.atol", atol)?,
            h_min: positive(source, "simulation.integrator.h_min_s", h_min_s)?,
        },
    };
    let mode = match s.controller_mode {
        ModeDoc::Continuous {} => ControllerMode::Continuous,
        ModeDoc::Sampled { period_s } => ControllerMode::Sampled {
            period: positive(source, "simulation.controller_mode.period_s", period_s)?,
        },
    };
    Ok(SimConfig {
        duration,
        step,
        integrator,
        mode,
        torque_limits: Vector::<N>::from(limits),
        steady_state_start: ss,
        q0: Vector::<N>::from(q0),
        qd0: Vector::<N>::from(qd0),
    })
}

/// Builds the plan of an `N`-joint plant `plant` (lengths already checked against N).
fn plan<P: RobotModel<N> + 'static, const N: usize>(
    source: &str,
    doc: &ScenarioDoc,
    plant: P,
    donor: Option<&AnyPlan>,
) -> Result<(SimPlan<P, N>, ModelParams), DocError> {
    let (ctrl, ctrl_params) = controller_model::<N>(source, &doc.controller_model)?;
    let traj = trajectory::<N>(source, &doc.trajectory)?;
    let config = sim_config::<N>(source, doc)?;
    let plan = match donor.and_then(|d| d.downcast::<P, N>()) {
        Some(d) => SimPlan::new_like(plant, ctrl, traj, config, d),
        None => SimPlan::new(plant, ctrl, traj, config),
    };
    let mut plan = plan.map_err(|e| sim_error(source, e))?;
    if let IntegratorDoc::Dp45 {
        max_steps: Some(n), ..
    } = doc.simulation.integrator
    {
        plan = plan
            .with_adaptive_budget(n)
            .map_err(|e| sim_error(source, e))?;
    }
    if let Some(r) = &doc.rig {
        let rig = Rig {
            delay_samples: r.delay_samples,
            noise_seed: r.noise_seed,
            joints: std::array::from_fn(|i| r.joints[i]),
            metrics_from: r.metrics_from,
        };
        plan = plan.with_rig(rig).map_err(|e| sim_error(source, e))?;
    }
    Ok((plan, ctrl_params))
}

impl LoadedScenario {
    /// Parses, validates and prepares a scenario. `source` names it in errors.
    ///
    /// The DOF n comes from the plant (2 for `two_link_arm`, the number of links of a
    /// `serial_chain`); `torque_limits_nm`, `trajectory.joints`, `initial_state.q_rad` and
    /// `initial_state.qd_rad_s` must have n entries, and the controller model n joints. The
    /// scenario's `torque_limits_nm` are the limits the simulator saturates to; a chain's
    /// per-link `torque_limit_nm` is data only.
    pub fn parse(text: &str, source: &str) -> Result<LoadedScenario, DocError> {
        Self::parse_like(text, source, None)
    }

    /// [`LoadedScenario::parse`] of a plant variant of `nominal` (docs/rig.md §9.6): when
    /// its controller model and trajectory are `nominal`'s, its plan shares `nominal`'s
    /// references ([`sim::SimPlan::new_like`]) instead of computing them again.
    pub(crate) fn parse_variant(
        text: &str,
        source: &str,
        nominal: &LoadedScenario,
    ) -> Result<LoadedScenario, DocError> {
        Self::parse_like(text, source, Some(nominal))
    }

    fn parse_like(
        text: &str,
        source: &str,
        nominal: Option<&LoadedScenario>,
    ) -> Result<LoadedScenario, DocError> {
        let value = parse_object(text, source, "a scenario", SCENARIO_FORMAT)?;
        let mut doc: ScenarioDoc = parse_typed(text, source)?;
        let mut value = value;
        resolve_urdf(
            source,
            "plant",
            &doc.plant.model,
            &doc.plant.urdf,
            &mut doc.plant.chain,
            &mut value,
        )?;
        resolve_urdf(
            source,
            "controller_model",
            &doc.controller_model.model,
            &doc.controller_model.urdf,
            &mut doc.controller_model.chain,
            &mut value,
        )?;
        if doc.plant.model == "urdf" && doc.torque_limits_nm.is_empty() {
            if let Some(c) = &doc.plant.chain {
                doc.torque_limits_nm = c.links.iter().map(|l| l.torque_limit_nm).collect();
                if let Some((k, _)) = doc
                    .torque_limits_nm
                    .iter()
                    .enumerate()
                    .find(|(_, l)| !l.is_finite())
                {
                    return Err(DocError::new(
                        source,
                        "torque_limits_nm",
                        format!("required: joint {} of the URDF has no effort limit", k + 1),
                    ));
                }
            }
        }
        let digest = canonical_digest(&value);
        let original = doc.clone();
        let doc = without_replaced_coulomb(doc);
        // The references depend on the controller model, the trajectory and the time grid
        // (which `SimPlan::new_like` checks).
        let donor = nominal
            .filter(|n| {
                n.doc.controller_model == original.controller_model
                    && n.doc.trajectory == original.trajectory
            })
            .map(|n| &n.plan);

        let plant_part = model_part(
            source,
            "plant",
            &doc.plant.model,
            &doc.plant.params,
            &doc.plant.chain,
        )?;
        // Fail on the controller model's kind before its parameters.
        let _ = model_part(
            source,
            "controller_model",
            &doc.controller_model.model,
            &doc.controller_model.params,
            &doc.controller_model.chain,
        )?;
        let (n, model) = match plant_part {
            Ok(_) => (2, "two_link_arm"),
            Err(c) => (chain_dof(source, "plant", c)?, "serial_chain"),
        };
        let tl = doc.torque_limits_nm.len();
        if tl != n {
            return Err(DocError::new(
                source,
                "torque_limits_nm",
                format!("must have one value per joint ({n} for the {model}), got {tl}"),
            ));
        }
        check_len(
            source,
            "trajectory.joints",
            doc.trajectory.joints(),
            n,
            "entry",
        )?;
        check_len(
            source,
            "initial_state.q_rad",
            doc.initial_state.q_rad.len(),
            n,
            "value",
        )?;
        check_len(
            source,
            "initial_state.qd_rad_s",
            doc.initial_state.qd_rad_s.len(),
            n,
            "value",
        )?;
        if let Some(r) = &doc.rig {
            check_len(source, "rig.joints", r.joints.len(), n, "entry")?;
        }

        let (plan, plant_params, controller_params) = match plant_part {
            Ok(p) => {
                let pp = arm_params(source, "plant", p, doc.plant.coulomb_friction)?;
                let (plan, cp) = plan::<_, 2>(source, &doc, TwoLinkArm::new(pp.clone()), donor)?;
                (AnyPlan::TwoLink(plan), ModelParams::TwoLink(pp), cp)
            }
            Err(c) => {
                let coulomb = doc.plant.coulomb_friction;
                macro_rules! chain_plan {
                    ($n:literal, $variant:ident) => {{
                        let (ch, pp) = chain::<$n>(source, "plant", c, coulomb)?;
                        let (plan, cp) = plan::<_, $n>(source, &doc, ch, donor)?;
                        (AnyPlan::$variant(plan), ModelParams::Chain(pp), cp)
                    }};
                }
                match n {
                    1 => chain_plan!(1, Chain1),
                    2 => chain_plan!(2, Chain2),
                    3 => chain_plan!(3, Chain3),
                    4 => chain_plan!(4, Chain4),
                    5 => chain_plan!(5, Chain5),
                    6 => chain_plan!(6, Chain6),
                    7 => chain_plan!(7, Chain7),
                    _ => unreachable!("chain_dof checked 1..=MAX_DOF"),
                }
            }
        };
        let mut warnings = Vec::new();
        if let ModelParams::Chain(c) = &plant_params {
            check_joint_limits(source, &doc, c, &plan)?;
            warnings = implausible(c);
        }
        Ok(LoadedScenario {
            doc: original,
            source: source.to_string(),
            digest,
            plant_params,
            controller_params,
            plan,
            warnings,
        })
    }
}

/// Samples of the desired trajectory checked against a chain's joint limits.
pub const LIMIT_SAMPLES: usize = 2001;

/// A chain's initial state and desired trajectory (at [`LIMIT_SAMPLES`] times over [0, T])
/// must stay within each link's `joint_limits_rad`: the error names the joint, the time and
/// the value.
fn check_joint_limits(
    source: &str,
    doc: &ScenarioDoc,
    c: &ChainParams,
    plan: &AnyPlan,
) -> Result<(), DocError> {
    for (j, (l, &q)) in c.links.iter().zip(&doc.initial_state.q_rad).enumerate() {
        let [lo, hi] = l.joint_limits_rad;
        if !(lo..=hi).contains(&q) {
            return Err(DocError::new(
                source,
                format!("initial_state.q_rad[{j}]"),
                format!(
                    "joint {} starts at {q} rad, outside its joint limits [{lo}, {hi}] rad \
                     (plant.chain.links[{j}].joint_limits_rad)",
                    j + 1
                ),
            ));
        }
    }
    let first_out: Option<(usize, f64, f64)> = crate::with_plan!(plan, |p| {
        let t_end = p.config().duration;
        (0..LIMIT_SAMPLES).find_map(|k| {
            let t = t_end * k as f64 / (LIMIT_SAMPLES - 1) as f64;
            let qd = p.trajectory().eval(t).q;
            c.links.iter().enumerate().find_map(|(j, l)| {
                let [lo, hi] = l.joint_limits_rad;
                (!(lo..=hi).contains(&qd[j])).then_some((j, t, qd[j]))
            })
        })
    });
    if let Some((j, t, q)) = first_out {
        let [lo, hi] = c.links[j].joint_limits_rad;
        return Err(DocError::new(
            source,
            format!("trajectory.joints[{j}]"),
            format!(
                "the desired position of joint {} leaves its joint limits [{lo}, {hi}] rad at \
                 t = {} s (qd = {} rad; plant.chain.links[{j}].joint_limits_rad)",
                j + 1,
                sfc::numfmt::significant(t, 4),
                sfc::numfmt::significant(q, 6)
            ),
        ));
    }
    Ok(())
}

/// Warnings about a chain no arm on a bench has: a link longer than 10 m (a or d), a link
/// heavier than 10 t, an inertia above 1e4 kg m^2.
fn implausible(c: &ChainParams) -> Vec<String> {
    let mut w = Vec::new();
    for (j, l) in c.links.iter().enumerate() {
        for (what, v, limit, unit) in [
            ("a_m", l.a_m.abs(), 10.0, "m"),
            ("d_m", l.d_m.abs(), 10.0, "m"),
            ("mass_kg", l.mass_kg, 1e4, "kg"),
        ] {
            if v > limit {
                w.push(format!(
                    "plant.chain.links[{j}].{what} = {v} {unit}: physically implausible for an \
                     arm (more than {limit} {unit}); check the units"
                ));
            }
        }
    }
    w
}

/// The document with the plant's Coulomb level zeroed on every joint that has a rig friction
/// law (the law replaces it, docs/rig.md §9.3). Joint counts are checked later; entries
/// beyond the plant's joints are left alone.
fn without_replaced_coulomb(mut doc: ScenarioDoc) -> ScenarioDoc {
    let Some(rig) = &doc.rig else {
        return doc;
    };
    for (j, r) in rig.joints.iter().enumerate() {
        if r.friction.is_none() {
            continue;
        }
        doc.plant.coulomb_nm_mut(j).for_each(|x| *x = 0.0);
    }
    doc
}

/// Maps a configuration error of the simulator to the document field it came from.
fn sim_error(source: &str, e: SimError) -> DocError {
    match e {
        SimError::InvalidConfig { field, message } if field.starts_with("rig") => {
            // "joint 2: ..." of a per-joint setting names rig.joints[1].<setting>.
            let rest = field.strip_prefix("rig.").unwrap_or("");
            match message
                .strip_prefix("joint ")
                .and_then(|m| m.split_once(": "))
                .and_then(|(j, m)| Some((j.parse::<usize>().ok()?, m)))
            {
                Some((j, m)) if j >= 1 && rest != "delay_samples" => DocError::new(
                    source,
                    format!("rig.joints[{}].{rest}", j - 1),
                    m.to_string(),
                ),
                _ => DocError::new(source, field, message),
            }
        }
        SimError::InvalidConfig { field, message } => {
            let doc_field = match field {
                "duration" => "simulation.duration_s",
                "step" => "simulation.step_s",
                "steady_state_start" => "simulation.steady_state_start_s",
                "torque_limits" => "torque_limits_nm",
                "q0" => "initial_state.q_rad",
                "qd0" => "initial_state.qd_rad_s",
                "mode.period" => "simulation.controller_mode.period_s",
                "integrator.rtol" => "simulation.integrator.rtol",
                "integrator.atol" => "simulation.integrator.atol",
                "integrator.h_min" => "simulation.integrator.h_min_s",
                "integrator.max_steps" => "simulation.integrator.max_steps",
                "mode" | "period" => "simulation.controller_mode",
                "integrator" | "rtol" | "atol" | "h_min" => "simulation.integrator",
                other => other,
            };
            DocError::new(source, doc_field, message)
        }
        SimError::NonFiniteReference { t } => DocError::new(
            source,
            "trajectory",
            format!(
                "the desired trajectory or its feedforward (inverse dynamics of \
                 controller_model) is not finite at t = {t} s: check the trajectory's \
                 parameters (trajectory.joints) and the controller model's"
            ),
        ),
        other => DocError::new(source, "", other.to_string()),
    }
}
