//! `sfc-tuning`: the tuning problems: SFC+ff and PD+ff controllers of a scenario's arm,
//! encoded as genomes (every genome a valid sectorial SFC by construction, docs/sfc.md §4), scored
//! by one closed-loop simulation each (`sim::SimPlan::metrics`, or several in lockstep)
//! under the cost of a tuning document (`sfc-tune/tuning@1`), searched with the GA of the
//! `ga` crate, and written back as controller definitions with provenance.

#![warn(missing_docs)]

pub mod cost;
pub mod encoding;
pub mod init;
pub mod objectives;
pub mod rules;
pub mod session;

use std::fmt::Write as _;

use ga::checkpoint::{CheckpointFile, FileCheckpoint};
use ga::{
    build_strategy, Algorithm, Executor, GaError, GaOutcome, GaSettings, GaState, Observer,
    ObserverMode, Problem, Strategy, Termination, TerminationReason,
};
use rayon::prelude::*;
use robot::{RobotModel, Vector};
use serde_json::{json, Value};
use sfc::Sfc;
use sfc_docs::{ControllerBody, ControllerDoc, LoadedScenario};
use sim::batch::{PlanBatch, Simd};
use sim::{JointMetrics, PdFf, SfcFf, SimError, SimPlan};

pub use cost::{CostBreakdown, CostEval, CostSpec, GainCap, SaturationMeasure};
// The tuning and problem documents are typed in the documents crate; re-exported here for
// the tuner's users.
pub use encoding::{
    ControllerKind, Encoding, InertParameter, NearBound, PdEncoding, SfcEncoding, NEAR_BOUND,
};
pub use objectives::{
    FrontSet, Objective, ObjectiveInputs, ObjectivesSpec, ParetoCheckpoint, ParetoResult,
    ParetoRun, ParetoRunState, PARETO_CHECKPOINT_FORMAT,
};
pub use session::{Evaluator, LoadedProblem, Session};
pub use sfc_docs::tuning::{
    default_tuning_text, tuning_schema, LoadedTuning, TuningDoc, DEFAULT_TUNING_NAME, TUNING_FORMAT,
};
pub use sfc_docs::{
    problem_schema, Aggregate, ProblemDoc, ProblemKind, RobustSpec, PROBLEM_FORMAT,
};

/// Errors of the tuning layer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TuneError {
    /// A tuning document problem; `field` is the JSON path (empty for the whole document).
    #[error("{source_name}: {}{message}", if field.is_empty() { String::new() } else { format!("{field}: ") })]
    Tuning {
        /// File name or `<embedded default tuning>`.
        source_name: String,
        /// JSON path of the offending value, e.g. `sfc.joints[1].singleton_max_nm`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The tuning document does not fit the scenario (e.g. joint counts).
    #[error("tuning document {tuning} does not fit scenario {scenario}: {message}")]
    Mismatch {
        /// Tuning source.
        tuning: String,
        /// Scenario source.
        scenario: String,
        /// What differs.
        message: String,
    },
    /// The GA failed (settings, checkpoint).
    #[error(transparent)]
    Ga(#[from] GaError),
    /// The tuned controller fails a check of `sfc-tune check` (a sectorial condition or a
    /// property P1..P6); it is not written.
    #[error("the tuned controller fails `sfc-tune check`: joint {joint}: {message}")]
    Unverified {
        /// Joint, 1-based.
        joint: usize,
        /// The failed condition or property with its worst value.
        message: String,
    },
}

impl From<sfc_docs::DocError> for TuneError {
    /// A tuning or problem document's error, with its source, field and message.
    fn from(e: sfc_docs::DocError) -> TuneError {
        TuneError::Tuning {
            source_name: e.source_name,
            field: e.field,
            message: e.message,
        }
    }
}

/// Command-line style overrides of a tuning document's GA settings and budget.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overrides {
    /// Replaces `ga.seed`.
    pub seed: Option<u64>,
    /// Replaces `ga.population` (elitism is capped to population - 1), and the population of
    /// the chosen strategy's section (`ga.de`, `ga.shade`, `ga.cmaes`) when it sets one or the
    /// strategy is CMA-ES (whose default population is not the GA's).
    pub population: Option<usize>,
    /// Replaces `termination.max_generations` of the run.
    pub generations: Option<u64>,
    /// Joint-by-joint tuning: search only this joint's parameters (1-based), the other
    /// joints keep the values of [`Overrides::base`] (required with it).
    pub joint: Option<usize>,
    /// The controller whose other joints stay fixed in a joint-by-joint run; it must be of
    /// the kind being tuned and have one entry per joint of the arm.
    pub base: Option<ControllerDoc>,
    /// A controller that seeds the initial population of the run of its kind (it must lie
    /// in the search space); not with a joint focus (there the base seeds it).
    pub initial: Option<ControllerDoc>,
    /// The most SIMD the batched fitness evaluations may use (`None`: all the processor
    /// has). The results are bitwise the same with every choice, so it is not part of the
    /// run's digest; it is there to check that, and to compare speeds.
    pub simd: Option<Simd>,
}

/// Joint-by-joint tuning: the genome encodes one joint, the others come from a base
/// controller.
#[derive(Clone, Debug)]
struct Focus {
    /// 0-based joint.
    joint: usize,
    /// The base controller's body (n joints).
    base: ControllerBody,
    /// Its SFCs (sfc_ff bases only), validated once.
    base_sfcs: Vec<Sfc>,
}

impl Focus {
    /// Splices the one-joint body `one` into the base.
    fn splice(&self, one: ControllerBody) -> ControllerBody {
        match (self.base.clone(), one) {
            (ControllerBody::SfcFf(mut all), ControllerBody::SfcFf(mut one)) => {
                all[self.joint] = one.remove(0);
                ControllerBody::SfcFf(all)
            }
            (ControllerBody::PdFf { mut kp, mut kv }, ControllerBody::PdFf { kp: p, kv: v }) => {
                kp[self.joint] = p[0];
                kv[self.joint] = v[0];
                ControllerBody::PdFf { kp, kv }
            }
            (base, _) => base,
        }
    }
}

/// One tuning run, fully set up: encoding, effective GA settings and budget, setup digest.
#[derive(Clone, Debug)]
pub struct TuneRun {
    kind: ControllerKind,
    encoding: Encoding,
    settings: GaSettings,
    termination: Termination,
    cost: CostSpec,
    digest: String,
    scenario_source: String,
    scenario_digest: String,
    tuning_source: String,
    tuning_digest: String,
    focus: Option<Focus>,
    simd: Simd,
    robust: Option<RobustSpec>,
    /// The genome of [`Overrides::initial`], seeding the initial population.
    initial: Option<Vec<f64>>,
}

/// The cost of one genome: decode, simulate, score. Pure, `Sync`, allocation only for the
/// controller's construction (a few small vectors), none in the simulation.
pub struct ControllerProblem<'a, P: RobotModel<N>, const N: usize> {
    plan: &'a SimPlan<P, N>,
    encoding: &'a Encoding,
    cost: &'a CostSpec,
    limits: [f64; N],
    focus: Option<&'a Focus>,
    /// The plan's lockstep simulator, if it has one ([`lockstep`]): [`Problem::cost_batch`]
    /// runs that many candidates at once, bitwise equal to [`Problem::cost`].
    batch: Option<Lockstep<'a>>,
}

/// Writes the costs of several genomes into the index-aligned slots (`costs[i]` of
/// `genomes[i]`, bitwise equal to [`Problem::cost`] of each).
type BatchCosts<'a> = Box<dyn Fn(&[Vec<f64>], &mut [f64]) + Sync + 'a>;

/// A lockstep batch simulator: its lane count and the costs of up to that many genomes.
struct Lockstep<'a> {
    lanes: usize,
    costs: BatchCosts<'a>,
}

/// The genomes of one lockstep batch on `bp`, decoded under `encoding` and simulated
/// together: per genome, index-aligned, its simulation result and its gain-cap penalty
/// under `cost` (0 without `cost.gain_cap`), or `None` for a genome that gives no controller.
fn batch_runs<P: RobotModel<N> + 'static, const N: usize>(
    bp: &PlanBatch<'_, P, N>,
    encoding: &Encoding,
    cost: &CostSpec,
    genomes: &[Vec<f64>],
) -> Vec<Option<(Result<sim::Metrics<N>, SimError>, f64)>> {
    let capped = cost.gain_cap.is_some();
    match encoding {
        Encoding::Sfc(e) => {
            let cs: Vec<Option<SfcFf<N>>> =
                genomes.iter().map(|g| e.controller::<N>(g).ok()).collect();
            let refs: Vec<&SfcFf<N>> = cs.iter().flatten().collect();
            let mut results = bp.metrics_batch(&refs).into_iter();
            cs.iter()
                .map(|c| {
                    let c = c.as_ref()?;
                    let penalty = if capped {
                        let (kp, kv) = sfc_gains(c.sfcs());
                        cost.gain_penalty(&kp, &kv)
                    } else {
                        0.0
                    };
                    Some((results.next().expect("one result per law"), penalty))
                })
                .collect()
        }
        Encoding::Pd(e) => {
            let cs: Vec<PdFf<N>> = genomes.iter().map(|g| e.controller::<N>(g)).collect();
            let refs: Vec<&PdFf<N>> = cs.iter().collect();
            bp.metrics_batch(&refs)
                .into_iter()
                .zip(genomes)
                .map(|(r, g)| {
                    let penalty = if capped {
                        let (kp, kv) = e.gains(g);
                        cost.gain_penalty(&kp, &kv)
                    } else {
                        0.0
                    };
                    Some((r, penalty))
                })
                .collect()
        }
    }
}

/// The lockstep batch costs of `plan` under `encoding` and `cost`, if the plan has a
/// lockstep simulator ([`PlanBatch`]: the 2-DOF arm with DP5 and a continuous controller or
/// a rig without friction laws, or a serial chain, DH or URDF, with DP5 and a continuous
/// controller without rig); every other plan is simulated once per genome.
fn lockstep<'a, P: RobotModel<N> + 'static, const N: usize>(
    plan: &'a SimPlan<P, N>,
    simd: Simd,
    encoding: &'a Encoding,
    cost: &'a CostSpec,
) -> Option<Lockstep<'a>> {
    let bp = PlanBatch::new(plan).with_simd(simd);
    if !bp.is_lockstep() {
        return None;
    }
    let lanes = bp.lanes();
    let limits = torque_limits(plan);
    let costs = move |genomes: &[Vec<f64>], costs: &mut [f64]| {
        for (c, run) in costs
            .iter_mut()
            .zip(batch_runs(&bp, encoding, cost, genomes))
        {
            *c = match run {
                Some((r, penalty)) => penalized(cost, cost.of_result(&r, &limits), penalty),
                None => cost.diverged_cost,
            };
        }
    };
    Some(Lockstep {
        lanes,
        costs: Box::new(costs),
    })
}

impl<P: RobotModel<N>, const N: usize> Problem for ControllerProblem<'_, P, N> {
    fn batch_size(&self) -> usize {
        self.batch.as_ref().map_or(1, |b| b.lanes)
    }

    fn cost_batch(&self, genomes: &[Vec<f64>], costs: &mut [f64]) {
        match &self.batch {
            Some(b) => (b.costs)(genomes, costs),
            None => {
                for (c, g) in costs.iter_mut().zip(genomes) {
                    *c = self.cost(g);
                }
            }
        }
    }

    fn cost(&self, genome: &[f64]) -> f64 {
        // Simulate the concrete law (not `AnyController`) so the control law is inlined
        // into the integrator's stage loop without a per-stage dispatch.
        let mut penalty = 0.0;
        let r = match (self.encoding, self.focus) {
            (Encoding::Sfc(e), None) => match e.controller::<N>(genome) {
                Ok(c) => {
                    if self.cost.gain_cap.is_some() {
                        let (kp, kv) = sfc_gains(c.sfcs());
                        penalty = self.cost.gain_penalty(&kp, &kv);
                    }
                    self.plan.metrics(&c)
                }
                Err(_) => return self.cost.diverged_cost,
            },
            (Encoding::Pd(e), None) => {
                let (kp, kv) = e.gains(genome);
                penalty = self.cost.gain_penalty(&kp, &kv);
                self.plan.metrics(&e.controller::<N>(genome))
            }
            (Encoding::Sfc(e), Some(f)) => {
                let one = match e.controller::<1>(genome) {
                    Ok(c) => c,
                    Err(_) => return self.cost.diverged_cost,
                };
                let mut sfcs = f.base_sfcs.clone();
                sfcs[f.joint] = one.sfcs()[0].clone();
                let Ok(arr) = <[Sfc; N]>::try_from(sfcs) else {
                    return self.cost.diverged_cost;
                };
                if self.cost.gain_cap.is_some() {
                    let (kp, kv) = sfc_gains(&arr);
                    penalty = self.cost.gain_penalty(&kp, &kv);
                }
                self.plan.metrics(&SfcFf::new(arr))
            }
            (Encoding::Pd(e), Some(f)) => {
                let (kp1, kv1) = e.gains(genome);
                let ControllerBody::PdFf { kp, kv } = &f.base else {
                    return self.cost.diverged_cost;
                };
                let mut kp = Vector::<N>::from_column_slice(kp);
                let mut kv = Vector::<N>::from_column_slice(kv);
                kp[f.joint] = kp1[0];
                kv[f.joint] = kv1[0];
                penalty = self.cost.gain_penalty(kp.as_slice(), kv.as_slice());
                self.plan.metrics(&PdFf::new(kp, kv))
            }
        };
        penalized(self.cost, self.cost.of_result(&r, &self.limits), penalty)
    }
}

/// The cost terms of `run`'s `genomes` on `plan`, index-aligned and bitwise those of
/// [`score_on`] of each genome's controller, in lockstep chunks of the plan's lane count
/// ([`PlanBatch`]) on the current rayon pool (the result does not depend on its thread
/// count); `None` when the plan has no lockstep simulator or the run tunes one joint.
pub(crate) fn breakdowns_on<P: RobotModel<N> + 'static, const N: usize>(
    plan: &SimPlan<P, N>,
    run: &TuneRun,
    genomes: &[Vec<f64>],
) -> Option<Vec<CostBreakdown>> {
    let bp = PlanBatch::new(plan).with_simd(run.simd);
    if run.focus.is_some() || !bp.is_lockstep() {
        return None;
    }
    let cost = &run.cost;
    let limits = torque_limits(plan);
    let chunk = |gs: &[Vec<f64>]| -> Vec<CostBreakdown> {
        batch_runs(&bp, &run.encoding, cost, gs)
            .into_iter()
            .map(|run| match run {
                Some((Ok(m), penalty)) => {
                    cost.with_gain_penalty(cost.breakdown(&m.joints, &limits), penalty)
                }
                Some((Err(_), _)) | None => cost.diverged(),
            })
            .collect()
    };
    Some(
        genomes
            .par_chunks(bp.lanes().max(1))
            .flat_map_iter(chunk)
            .collect(),
    )
}

/// `cost` plus a gain penalty, unless the run diverged (its cost stays the documented one).
fn penalized(spec: &CostSpec, cost: f64, penalty: f64) -> f64 {
    if cost == spec.diverged_cost || penalty == 0.0 {
        cost
    } else {
        let t = cost + penalty;
        if t.is_finite() {
            t
        } else {
            spec.diverged_cost
        }
    }
}

/// The SFCs' local gains at the origin (the larger one-sided slope of each), as (Kp, Kv)
/// per joint, N m/rad and N m s/rad.
pub fn sfc_gains(sfcs: &[Sfc]) -> (Vec<f64>, Vec<f64>) {
    sfcs.iter()
        .map(|s| {
            let g = sfc::analysis::local_gains(&sfc::analysis::Probe::from_sfc(s));
            (g.kp.max(g.kp_left), g.kv.max(g.kv_left))
        })
        .unzip()
}

/// (Kp, Kv) per joint of a controller definition: the PD gains, or the SFCs' local gains;
/// `None` for an invalid SFC.
pub fn doc_gains(doc: &ControllerDoc) -> Option<(Vec<f64>, Vec<f64>)> {
    body_gains(&doc.body)
}

/// (Kp, Kv) per joint of a controller body ([`doc_gains`]).
pub fn body_gains(body: &ControllerBody) -> Option<(Vec<f64>, Vec<f64>)> {
    match body {
        ControllerBody::PdFf { kp, kv } => Some((kp.clone(), kv.clone())),
        ControllerBody::SfcFf(specs) => {
            let sfcs: Vec<Sfc> = specs
                .iter()
                .map(|s| Sfc::new(s.clone()).ok())
                .collect::<Option<_>>()?;
            Some(sfc_gains(&sfcs))
        }
    }
}

/// Score and metrics of one controller under a cost.
#[derive(Clone, Debug)]
pub struct Score {
    /// The cost and its terms.
    pub cost: CostBreakdown,
    /// Per-joint metrics, if the simulation completed.
    pub metrics: Option<Vec<JointMetrics>>,
    /// The simulation error, if it failed.
    pub error: Option<SimError>,
}

/// The result of a tuning run.
#[derive(Clone, Debug)]
pub struct TuneResult {
    /// Controller kind.
    pub kind: ControllerKind,
    /// The tuned controller definition, with provenance.
    pub doc: ControllerDoc,
    /// Its score on the scenario.
    pub score: Score,
    /// Parameters left out of the search (or found inert), with their values.
    pub inert: Vec<InertParameter>,
    /// Searched parameters that ended at a search bound (`tune` warns about each).
    pub near_bounds: Vec<NearBound>,
    /// The design's (Kp, Kv) per joint: PD gains, or the SFCs' local gains at the origin.
    pub gains: Option<(Vec<f64>, Vec<f64>)>,
    /// The GA outcome (final state with history, termination reason, wall time).
    pub outcome: GaOutcome,
}

fn torque_limits<P: RobotModel<N>, const N: usize>(plan: &SimPlan<P, N>) -> [f64; N] {
    let l = plan.config().torque_limits;
    std::array::from_fn(|i| l[i])
}

/// Scores an already built controller definition on `scenario` under `cost`.
pub fn score_doc(
    scenario: &LoadedScenario,
    cost: &CostSpec,
    doc: &ControllerDoc,
) -> Result<Score, sfc_docs::DocError> {
    sfc_docs::with_plan!(&scenario.plan, |p| score_on(p, cost, doc))
}

/// [`score_doc`] on a concrete plan.
pub fn score_on<P: RobotModel<N>, const N: usize>(
    plan: &SimPlan<P, N>,
    cost: &CostSpec,
    doc: &ControllerDoc,
) -> Result<Score, sfc_docs::DocError> {
    let c = doc.build::<N>(&doc.display_name())?;
    let penalty = doc_penalty(cost, doc);
    Ok(score_of(plan, cost, penalty, plan.metrics(&c)))
}

/// The gain-cap penalty of `doc` under `cost` (the gains, for an SFC built and probed once
/// more, only when a cap needs them).
fn doc_penalty(cost: &CostSpec, doc: &ControllerDoc) -> f64 {
    match &cost.gain_cap {
        Some(_) => doc_gains(doc).map_or(0.0, |(kp, kv)| cost.gain_penalty(&kp, &kv)),
        None => 0.0,
    }
}

/// The score under `cost` of a simulation result on `plan`, with the gain-cap `penalty`.
fn score_of<P: RobotModel<N>, const N: usize>(
    plan: &SimPlan<P, N>,
    cost: &CostSpec,
    penalty: f64,
    run: Result<sim::Metrics<N>, SimError>,
) -> Score {
    match run {
        Ok(m) => Score {
            cost: cost.with_gain_penalty(cost.breakdown(&m.joints, &torque_limits(plan)), penalty),
            metrics: Some(m.joints),
            error: None,
        },
        Err(e) => Score {
            cost: cost.diverged(),
            metrics: None,
            error: Some(e),
        },
    }
}

/// [`score_on`] of `doc` on each of `plans` (the plant variants of one scenario,
/// docs/rig.md §9.6), index-aligned and bit for bit the same, with at most the instruction
/// set `simd`: serial-chain variants run in lockstep, eight (AVX-512) or four (AVX2) at a
/// time, 2-DOF variants eight at a time ([`sim::batch::metrics_over_plans`]), the others
/// one at a time.
pub fn score_variants(
    plans: &[&sfc_docs::AnyPlan],
    cost: &CostSpec,
    doc: &ControllerDoc,
    simd: Simd,
) -> Result<Vec<Score>, sfc_docs::DocError> {
    match plans.first() {
        Some(first) => sfc_docs::with_plan!(first, |p| score_over(p, plans, cost, doc, simd)),
        None => Ok(Vec::new()),
    }
}

/// [`score_variants`] with the first plan's type: every plan of that type (else one at a
/// time).
fn score_over<P: RobotModel<N> + 'static, const N: usize>(
    _first: &SimPlan<P, N>,
    plans: &[&sfc_docs::AnyPlan],
    cost: &CostSpec,
    doc: &ControllerDoc,
    simd: Simd,
) -> Result<Vec<Score>, sfc_docs::DocError> {
    let typed: Option<Vec<&SimPlan<P, N>>> = plans.iter().map(|a| a.downcast::<P, N>()).collect();
    let Some(typed) = typed else {
        return plans
            .iter()
            .map(|a| sfc_docs::with_plan!(a, |p| score_on(p, cost, doc)))
            .collect();
    };
    let c = doc.build::<N>(&doc.display_name())?;
    let penalty = doc_penalty(cost, doc);
    let runs = match &c {
        sfc_docs::AnyController::Sfc(law) => sim::batch::metrics_over_plans(&typed, law, simd),
        sfc_docs::AnyController::Pd(law) => sim::batch::metrics_over_plans(&typed, law, simd),
    };
    Ok(typed
        .iter()
        .zip(runs)
        .map(|(p, r)| score_of(p, cost, penalty, r))
        .collect())
}

impl TuneRun {
    /// Sets up the `kind` run of `tuning` on `scenario` with `overrides`; checks that the
    /// document fits the scenario's arm.
    pub fn new(
        scenario: &LoadedScenario,
        tuning: &LoadedTuning,
        kind: ControllerKind,
        overrides: &Overrides,
    ) -> Result<TuneRun, TuneError> {
        let doc = &tuning.doc;
        // The fields are public: re-check, so no encoding is built from an invalid space.
        doc.validate(&tuning.source)?;
        let mismatch = |message: String| TuneError::Mismatch {
            tuning: tuning.source.clone(),
            scenario: scenario.source.clone(),
            message,
        };
        let n = scenario.dof();
        if let Some(r) = &doc.robust {
            sfc_docs::variants::validate_perturbations(
                &r.parameters,
                n,
                &tuning.source,
                "robust.parameters",
            )
            .map_err(|e| TuneError::Tuning {
                source_name: e.source_name,
                field: e.field,
                message: e.message,
            })?;
        }
        if doc.cost.joints() != n {
            return Err(mismatch(format!(
                "cost weights are for {} joints, the arm has {n}",
                doc.cost.joints()
            )));
        }
        let (encoding, mut termination) = match kind {
            ControllerKind::Sfc => {
                if doc.sfc.joints.len() != n {
                    return Err(mismatch(format!(
                        "sfc.joints has {} entries, the arm has {n} joints",
                        doc.sfc.joints.len()
                    )));
                }
                let mut space = doc.sfc.clone();
                if let Some(j) = overrides.joint {
                    space.joints = vec![space.joints[j.clamp(1, n) - 1].clone()];
                }
                (
                    Encoding::Sfc(SfcEncoding::new(&space)),
                    doc.sfc.termination.clone(),
                )
            }
            ControllerKind::Pd => {
                if doc.pd.joints.len() != n {
                    return Err(mismatch(format!(
                        "pd.joints has {} entries, the arm has {n} joints",
                        doc.pd.joints.len()
                    )));
                }
                let mut space = doc.pd.clone();
                if let Some(j) = overrides.joint {
                    space.joints = vec![space.joints[j.clamp(1, n) - 1].clone()];
                }
                (
                    Encoding::Pd(PdEncoding::new(&space)),
                    doc.pd.termination.clone(),
                )
            }
        };
        let focus = match (overrides.joint, &overrides.base) {
            (None, None) => None,
            (None, Some(_)) => {
                return Err(mismatch(
                    "a base controller is only used with a joint to tune (--joint)".into(),
                ))
            }
            (Some(_), None) => return Err(mismatch(
                "joint-by-joint tuning needs the controller whose other joints stay fixed (--base)"
                    .into(),
            )),
            (Some(j), Some(base)) => Some(focus(j, base, kind, n).map_err(mismatch)?),
        };
        let initial = match (&overrides.initial, &focus) {
            (None, _) => None,
            (Some(_), Some(_)) => {
                return Err(mismatch(
                    "--initial and --joint: a joint-by-joint run is seeded by its --base".into(),
                ))
            }
            (Some(c), None)
                if matches!(
                    (&c.body, kind),
                    (ControllerBody::SfcFf(_), ControllerKind::Pd)
                        | (ControllerBody::PdFf { .. }, ControllerKind::Sfc)
                ) =>
            {
                None
            }
            (Some(c), None) => Some(encoding.encode(c).map_err(|e| {
                mismatch(format!(
                    "the --initial controller {} lies outside the {} search space: {e}",
                    c.display_name(),
                    kind.name()
                ))
            })?),
        };
        let mut settings = doc.ga.clone();
        if let Some(s) = overrides.seed {
            settings.seed = s;
        }
        if let Some(p) = overrides.population {
            settings.population = p;
            settings.elitism = settings.elitism.min(p.saturating_sub(1));
            match settings.algorithm {
                Algorithm::Ga => {}
                Algorithm::De => {
                    if let Some(d) = settings.de.as_mut().filter(|d| d.population.is_some()) {
                        d.population = Some(p);
                    }
                }
                Algorithm::Shade => {
                    // Replaces a per-gene or budget population too (docs/tuning.md §8.12).
                    if let Some(d) = settings.shade.as_mut() {
                        d.population = Some(p);
                    }
                }
                Algorithm::Cmaes => {
                    settings
                        .cmaes
                        .get_or_insert_with(Default::default)
                        .population = Some(p);
                }
            }
        }
        if let Some(g) = overrides.generations {
            termination.max_generations = g;
        }
        // A setting that the command line's overrides or the strategy's own checks refuse is
        // the tuning document's field (with --population, say so).
        let named = |e: GaError| match e {
            GaError::InvalidSettings { field, message } => TuneError::Tuning {
                source_name: tuning.source.clone(),
                field: format!("ga.{field}"),
                message: if overrides.population.is_some() {
                    format!("{message} (with --population)")
                } else {
                    message
                },
            },
            other => TuneError::Ga(other),
        };
        settings.validate().map_err(named)?;
        // The digest covers everything that shapes the search, but not the budget, so a
        // finished run can be resumed with more generations.
        let mut step = build_strategy(encoding.bounds().clone(), &settings).map_err(named)?;
        // A population that follows the budget (shade.population_budget) is resolved here,
        // before the digest; a refused budget is reported by the run's driver, as before.
        let _ = step.set_budget(termination.max_evaluations);
        if let Some(m) = termination.max_evaluations {
            let first = step.initial_len();
            if m < first as u64 {
                return Err(TuneError::Tuning {
                    source_name: tuning.source.clone(),
                    field: format!("{}.termination.max_evaluations", kind.name()),
                    message: format!(
                        "must be at least the initial population ({first}), which is always evaluated, got {m}"
                    ),
                });
            }
        }
        let digest = ga::checkpoint::sha256_hex(
            format!(
                "sfc-tune/run@1\nkind={}\nscenario={}\ntuning={}\nencoding={}\nga={}\ncost={}\n{}",
                kind.name(),
                scenario.digest,
                tuning.digest,
                encoding.describe(),
                step.describe(),
                serde_json::to_string(&doc.cost).unwrap_or_default(),
                match &doc.robust {
                    None => String::new(),
                    Some(r) => format!("robust={}\n", serde_json::to_string(r).unwrap_or_default()),
                } + &match &initial {
                    None => String::new(),
                    Some(g) =>
                        format!("initial={}\n", serde_json::to_string(g).unwrap_or_default()),
                } + &match &focus {
                    None => String::new(),
                    Some(f) => format!(
                        "joint={}\nbase={}\n",
                        f.joint + 1,
                        ga::checkpoint::sha256_hex(
                            ControllerDoc {
                                name: None,
                                description: None,
                                body: f.base.clone(),
                                provenance: None,
                            }
                            .to_json_pretty()
                            .as_bytes()
                        )
                    ),
                },
            )
            .as_bytes(),
        );
        Ok(TuneRun {
            kind,
            encoding,
            settings,
            termination,
            cost: doc.cost.clone(),
            digest,
            scenario_source: scenario.source.clone(),
            scenario_digest: scenario.digest.clone(),
            tuning_source: tuning.source.clone(),
            tuning_digest: tuning.digest.clone(),
            focus,
            simd: overrides.simd.unwrap_or(Simd::Avx512),
            robust: doc.robust.clone(),
            initial,
        })
    }

    /// The joint tuned alone (1-based), in a joint-by-joint run.
    pub fn joint(&self) -> Option<usize> {
        self.focus.as_ref().map(|f| f.joint + 1)
    }

    /// The controller definition body of `genome` (all joints, also in a joint-by-joint run).
    pub fn body(&self, genome: &[f64]) -> ControllerBody {
        let b = self.encoding.body(genome);
        match &self.focus {
            None => b,
            Some(f) => f.splice(b),
        }
    }

    /// Controller kind.
    pub fn kind(&self) -> ControllerKind {
        self.kind
    }

    /// The setup digest (checkpoints of another setup are refused).
    pub fn digest(&self) -> &str {
        &self.digest
    }

    /// The encoding.
    pub fn encoding(&self) -> &Encoding {
        &self.encoding
    }

    /// Effective GA settings (with the strategy choice and its section).
    pub fn settings(&self) -> &GaSettings {
        &self.settings
    }

    /// The search strategy of this run ([`ga::build_strategy`] of the settings on the
    /// encoding's bounds).
    pub fn strategy(&self) -> Result<Box<dyn Strategy>, TuneError> {
        let mut step = build_strategy(self.encoding.bounds().clone(), &self.settings)?;
        // As the driver does (a population that follows the budget is resolved by it); a
        // refused budget is reported by the driver, as before.
        let _ = step.set_budget(self.termination.max_evaluations);
        Ok(step)
    }

    /// Checks a checkpointed state against this run's strategy, population and bounds; the
    /// error is `(field, rule)` with the field's path inside the state.
    pub fn check_state(&self, state: &GaState) -> Result<(), (String, String)> {
        match self.strategy() {
            Ok(s) => s.check_state(state),
            // Not reached for a run built by `TuneRun::new`, which built the strategy.
            Err(e) => Err((
                "strategy".into(),
                format!("the run's settings are invalid: {e}"),
            )),
        }
    }

    /// Effective termination.
    pub fn termination(&self) -> &Termination {
        &self.termination
    }

    /// The cost.
    pub fn cost(&self) -> &CostSpec {
        &self.cost
    }

    /// The fitness problem on `plan`; when the plan has a lockstep simulator (and the run
    /// has no joint focus) its [`Problem::cost_batch`] simulates several candidates at once,
    /// with costs bitwise equal to [`Problem::cost`].
    pub fn problem<'a, P: RobotModel<N> + 'static, const N: usize>(
        &'a self,
        plan: &'a SimPlan<P, N>,
    ) -> ControllerProblem<'a, P, N> {
        ControllerProblem {
            plan,
            encoding: &self.encoding,
            cost: &self.cost,
            limits: torque_limits(plan),
            focus: self.focus.as_ref(),
            batch: match self.focus {
                None => lockstep(plan, self.simd, &self.encoding, &self.cost),
                Some(_) => None,
            },
        }
    }

    /// The state of this run in checkpoint `file` (read from `path`), if it holds one;
    /// refuses a state from another setup.
    pub fn resume_state(
        &self,
        file: &CheckpointFile,
        path: &std::path::Path,
    ) -> Result<Option<GaState>, TuneError> {
        Ok(file.state_for(self.kind.name(), &self.digest, path)?)
    }

    /// Runs the GA, evaluating on `pool` (else the current rayon pool); the result does not
    /// depend on the pool's thread count.
    pub fn run<'o>(
        &self,
        scenario: &LoadedScenario,
        pool: Option<&'o rayon::ThreadPool>,
        resume: Option<GaState>,
        checkpoint: Option<(u64, FileCheckpoint)>,
        observers: Vec<(Box<dyn Observer + 'o>, ObserverMode)>,
    ) -> Result<TuneResult, TuneError> {
        let variants = match &self.robust {
            Some(r) => Some(self.variants(scenario, r)?),
            None => None,
        };
        let outcome = self.with_problem(scenario, variants.as_deref(), |p| {
            self.run_problem(p, pool, resume, checkpoint, observers)
        })?;
        self.finish_checked(scenario, outcome)
    }

    /// The tuned controller of `outcome` with provenance, checked as `sfc-tune check` checks
    /// it ([`TuneError::Unverified`] if it fails).
    pub(crate) fn finish_checked(
        &self,
        scenario: &LoadedScenario,
        outcome: GaOutcome,
    ) -> Result<TuneResult, TuneError> {
        let res = self.finish(scenario, outcome);
        verify(&res.doc)?;
        Ok(res)
    }

    /// Calls `f` with this run's fitness problem on `scenario`: the plan's own problem, or
    /// for a robust run the aggregate over the plant `variants` ([`TuneRun::variants`]).
    pub(crate) fn with_problem<R>(
        &self,
        scenario: &LoadedScenario,
        variants: Option<&[LoadedScenario]>,
        f: impl FnOnce(&dyn Problem) -> R,
    ) -> R {
        match (&self.robust, variants) {
            (Some(r), Some(variants)) => {
                let problem = RobustProblem {
                    parts: variants
                        .iter()
                        .map(|v| {
                            sfc_docs::with_plan!(&v.plan, |p| Box::new(self.problem(p))
                                as Box<dyn Problem + '_>)
                        })
                        .collect(),
                    aggregate: r.aggregate,
                };
                f(&problem)
            }
            _ => sfc_docs::with_plan!(&scenario.plan, |p| f(&self.problem(p))),
        }
    }

    /// The genome that seeds the initial population: the base controller's joint in a
    /// joint-by-joint run, else the `--initial` controller's.
    pub(crate) fn seed_genome(&self) -> Option<Vec<f64>> {
        self.base_genome().or_else(|| self.initial.clone())
    }

    /// The plant variants of a robust run (the nominal scenario first when asked).
    pub fn variants(
        &self,
        scenario: &LoadedScenario,
        r: &RobustSpec,
    ) -> Result<Vec<LoadedScenario>, TuneError> {
        sfc_docs::variants::variants(
            scenario,
            &r.parameters,
            r.variants,
            r.seed,
            r.include_nominal,
        )
        .map_err(|e| TuneError::Tuning {
            source_name: self.tuning_source.clone(),
            field: if e.field.starts_with("parameters") {
                format!("robust.{}", e.field)
            } else {
                "robust".into()
            },
            message: if e.field.starts_with("parameters") {
                e.message
            } else {
                format!("a plant variant is not a valid scenario: {e}")
            },
        })
    }

    /// The robust section of the run, if any.
    pub fn robust(&self) -> Option<&RobustSpec> {
        self.robust.as_ref()
    }

    fn run_problem<'o, Q: Problem + ?Sized>(
        &self,
        problem: &Q,
        pool: Option<&'o rayon::ThreadPool>,
        resume: Option<GaState>,
        checkpoint: Option<(u64, FileCheckpoint)>,
        observers: Vec<(Box<dyn Observer + 'o>, ObserverMode)>,
    ) -> Result<GaOutcome, TuneError> {
        let mut ex = Executor::from_strategy(problem, self.strategy()?, self.termination.clone());
        if let Some(p) = pool {
            ex = ex.with_pool(p);
        }
        for (o, mode) in observers {
            ex = ex.with_observer(BoxedObserver(o), mode);
        }
        if let Some((every, sink)) = checkpoint {
            ex = ex.with_checkpoint(every, sink);
        }
        if let Some(seed) = self.seed_genome() {
            ex = ex.with_seeds(vec![seed])?;
        }
        Ok(ex.run(resume)?)
    }

    /// In a joint-by-joint run, the base controller's tuned joint as a genome, if it lies in
    /// the search space: it seeds the initial population, so that (with elitism) the run can
    /// only improve on its base.
    pub fn base_genome(&self) -> Option<Vec<f64>> {
        let f = self.focus.as_ref()?;
        let one = match &f.base {
            ControllerBody::SfcFf(specs) => ControllerBody::SfcFf(vec![specs[f.joint].clone()]),
            ControllerBody::PdFf { kp, kv } => ControllerBody::PdFf {
                kp: vec![kp[f.joint]],
                kv: vec![kv[f.joint]],
            },
        };
        let doc = ControllerDoc {
            name: None,
            description: None,
            body: one,
            provenance: None,
        };
        self.encoding
            .encode(&doc)
            .ok()
            .filter(|g| self.encoding.bounds().contains(g))
    }

    fn finish(&self, scenario: &LoadedScenario, outcome: GaOutcome) -> TuneResult {
        let best = &outcome.state.best_genome;
        let mut inert = self.encoding.inert(best);
        let mut near_bounds = self.encoding.near_bounds(best);
        if let Some(f) = &self.focus {
            for i in &mut inert {
                i.joint = f.joint + 1;
            }
            for b in &mut near_bounds {
                b.joint = f.joint + 1;
            }
        }
        let mut doc = ControllerDoc {
            name: Some(format!(
                "{} tuned by sfc-tune (seed {}{})",
                match self.kind {
                    ControllerKind::Sfc => "SFC+ff",
                    ControllerKind::Pd => "PD+ff",
                },
                self.settings.seed,
                match self.settings.algorithm {
                    Algorithm::Ga => String::new(),
                    a => format!(", {}", a.name()),
                } + &match &self.focus {
                    Some(f) => format!(", joint {} only", f.joint + 1),
                    None => String::new(),
                } + &match &self.robust {
                    Some(r) => format!(", robust over {} plant variants", r.variants),
                    None => String::new(),
                }
            )),
            description: None,
            body: self.body(best),
            provenance: None,
        };
        let score = score_doc(scenario, &self.cost, &doc).unwrap_or_else(|_| Score {
            cost: self.cost.diverged(),
            metrics: None,
            error: None,
        });
        let gains = doc_gains(&doc);
        doc.provenance = Some(self.provenance(
            scenario,
            &outcome,
            &score,
            &inert,
            &near_bounds,
            gains.as_ref(),
        ));
        TuneResult {
            kind: self.kind,
            doc,
            score,
            inert,
            near_bounds,
            gains,
            outcome,
        }
    }

    fn provenance(
        &self,
        scenario: &LoadedScenario,
        outcome: &GaOutcome,
        score: &Score,
        inert: &[InertParameter],
        near_bounds: &[NearBound],
        gains: Option<&(Vec<f64>, Vec<f64>)>,
    ) -> Value {
        let _ = scenario;
        let mut v = json!({
            "tool": "sfc-tune",
            "version": env!("CARGO_PKG_VERSION"),
            "command": "tune",
            "controller": self.kind.name(),
            "seed": self.settings.seed,
            "ga": self.settings,
            "termination": self.termination,
            "termination_reason": outcome.reason,
            "generations": outcome.state.generation,
            "evaluations": outcome.state.evaluations,
            "scenario": { "source": self.scenario_source, "digest": self.scenario_digest },
            "tuning": { "source": self.tuning_source, "digest": self.tuning_digest },
            "run_digest": self.digest,
            "cost": score.cost.total,
            "cost_terms": score.cost,
            "ga_best_cost": outcome.state.best_cost,
            "metrics": score.metrics.clone().unwrap_or_default(),
            "inert_parameters": inert,
            "joint_only": self.focus.as_ref().map(|f| f.joint + 1),
            "parameters_at_bounds": near_bounds,
            "gains": gains.map(|(kp, kv)| json!({
                "kind": match self.kind {
                    ControllerKind::Sfc => "local gains of the SFCs at the origin",
                    ControllerKind::Pd => "PD gains",
                },
                "kp_nm_rad": kp,
                "kv_nm_s_rad": kv,
            })),
        });
        if let (Some(_), Some(obj)) = (&self.focus, v.as_object_mut()) {
            obj.insert("base_seeded".into(), self.base_genome().is_some().into());
        }
        // The GA's settings are `ga` itself; another strategy records its name and effective
        // settings (defaults filled in, population resolved), and its restarts for CMA-ES.
        let dim = self.encoding.bounds().dim();
        if let (Some(eff), Some(obj)) = (
            ga::effective_settings(&self.settings, dim, self.termination.max_evaluations),
            v.as_object_mut(),
        ) {
            let mut a = json!({ "name": self.settings.algorithm.name(), "settings": eff });
            if let Some(ga::StrategyState::Cmaes(c)) = &outcome.state.strategy {
                a["restarts"] = json!(c
                    .restarts
                    .iter()
                    .map(|r| json!({"generation": r.generation, "reason": r.reason, "lambda": r.lambda}))
                    .collect::<Vec<_>>());
            }
            obj.insert("algorithm".into(), a);
        }
        if let (Some(_), Some(obj)) = (&self.initial, v.as_object_mut()) {
            obj.insert("initial_seeded".into(), true.into());
        }
        if let (Some(r), Some(obj)) = (&self.robust, v.as_object_mut()) {
            // `cost` above is the nominal scenario's; the GA minimised the aggregate.
            obj.insert(
                "robust".into(),
                json!({
                    "variants": r.variants,
                    "seed": r.seed,
                    "include_nominal": r.include_nominal,
                    "aggregate": r.aggregate,
                    "aggregate_cost": outcome.state.best_cost,
                }),
            );
        }
        v
    }
}

/// What `sfc-tune check` requires of an SFC+ff design, on the tuned controller: every joint
/// satisfies the sectorial conditions and every numeric property P1..P6 holds
/// ([`sfc::analysis::analyse`]). PD+ff has nothing to check.
fn verify(doc: &ControllerDoc) -> Result<(), TuneError> {
    let ControllerBody::SfcFf(specs) = &doc.body else {
        return Ok(());
    };
    for (j, spec) in specs.iter().enumerate() {
        let fail = |message: String| TuneError::Unverified {
            joint: j + 1,
            message,
        };
        if let Some(e) = sfc::check_spec(spec).first() {
            return Err(fail(e.to_string()));
        }
        let sfc = Sfc::new(spec.clone()).map_err(|e| fail(e.to_string()))?;
        let analysis = sfc::analysis::analyse(&sfc);
        if let Some(c) = analysis.properties.iter().find(|c| !c.passed) {
            return Err(fail(format!(
                "property {:?} {} fails: worst {} at {:?} ({})",
                c.property, c.clause, c.worst, c.at, c.worst_is
            )));
        }
    }
    Ok(())
}

/// Validates a joint-by-joint setup: `joint` (1-based) of an `n`-joint arm, base controller
/// of the tuned kind with n joints.
fn focus(
    joint: usize,
    base: &ControllerDoc,
    kind: ControllerKind,
    n: usize,
) -> Result<Focus, String> {
    if !(1..=n).contains(&joint) {
        return Err(format!(
            "joint {joint} does not exist: the arm has joints 1 to {n}"
        ));
    }
    if base.joints() != n {
        return Err(format!(
            "the base controller (--base) has {} joint(s), the arm has {n}",
            base.joints()
        ));
    }
    let base_sfcs = match (&base.body, kind) {
        (ControllerBody::SfcFf(specs), ControllerKind::Sfc) => specs
            .iter()
            .enumerate()
            .map(|(i, s)| Sfc::new(s.clone()).map_err(|e| format!("base joint {}: {e}", i + 1)))
            .collect::<Result<Vec<_>, _>>()?,
        (ControllerBody::PdFf { .. }, ControllerKind::Pd) => Vec::new(),
        _ => {
            return Err(format!(
                "the base controller is {}, the run tunes {}",
                base.kind(),
                match kind {
                    ControllerKind::Sfc => "sfc_ff",
                    ControllerKind::Pd => "pd_ff",
                }
            ))
        }
    };
    Ok(Focus {
        joint: joint - 1,
        base: base.body.clone(),
        base_sfcs,
    })
}

/// A candidate's cost over several plant variants, aggregated (docs/rig.md §9.6). Batches
/// are passed to every variant's problem, so lockstep paths stay in use.
struct RobustProblem<'a> {
    parts: Vec<Box<dyn Problem + 'a>>,
    aggregate: Aggregate,
}

impl Problem for RobustProblem<'_> {
    fn cost(&self, genome: &[f64]) -> f64 {
        let costs: Vec<f64> = self.parts.iter().map(|p| p.cost(genome)).collect();
        self.aggregate.of(&costs, &mut Vec::new())
    }

    fn batch_size(&self) -> usize {
        self.parts.first().map_or(1, |p| p.batch_size())
    }

    fn cost_batch(&self, genomes: &[Vec<f64>], costs: &mut [f64]) {
        let k = self.parts.len();
        let mut all = vec![0.0; k * genomes.len()];
        for (v, p) in self.parts.iter().enumerate() {
            p.cost_batch(
                genomes,
                &mut all[v * genomes.len()..(v + 1) * genomes.len()],
            );
        }
        let mut one = Vec::with_capacity(k);
        let mut scratch = Vec::new();
        for (g, c) in costs.iter_mut().enumerate() {
            one.clear();
            one.extend((0..k).map(|v| all[v * genomes.len() + g]));
            *c = self.aggregate.of(&one, &mut scratch);
        }
    }
}

struct BoxedObserver<'o>(Box<dyn Observer + 'o>);

impl Observer for BoxedObserver<'_> {
    fn observe_init(&mut self, s: &GaState, t: &Termination) {
        self.0.observe_init(s, t)
    }
    fn observe_iter(&mut self, s: &GaState) {
        self.0.observe_iter(s)
    }
    fn observe_final(&mut self, s: &GaState, r: TerminationReason) {
        self.0.observe_final(s, r)
    }
}

/// The per-generation history as CSV: `generation,evaluations,best,mean,median` (costs in
/// shortest round-trip form, so the bytes are deterministic).
pub fn history_csv(state: &GaState) -> String {
    let mut s = String::from("generation,evaluations,best,mean,median\n");
    for h in &state.history {
        let _ = writeln!(
            s,
            "{},{},{},{},{}",
            h.generation, h.evaluations, h.best, h.mean, h.median
        );
    }
    s
}
