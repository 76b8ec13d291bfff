//! The entry points the fuzzer drives: every document loader (controller, scenario, tuning,
//! checkpoint, and the DH arm description inside a scenario) and, for what a loader accepts,
//! the library calls the commands make next: building the controller for the arm, a short
//! simulation, the inverse-dynamics terms, the `check` analysis and certificate, the FLL,
//! FIS and C exports, setting up a tune (with its robust variants) and resuming a checkpoint
//! for one generation.

use std::path::{Path, PathBuf};

use ga::checkpoint::{CheckpointFile, FileCheckpoint};
use robot::RobotModel;
use serde_json::Value;
use sfc_docs::{ControllerBody, ControllerDoc, DocError, LoadedScenario};
use sfc_tuning::{ControllerKind, LoadedTuning, Overrides, TuneError, TuneRun};
use sim::SimPlan;

/// What kind of document a fixture is (by its `format` tag; an arm has none).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// `sfc-tune/controller@1`.
    Controller,
    /// `sfc-tune/scenario@1`.
    Scenario,
    /// `sfc-tune/tuning@1`.
    Tuning,
    /// `sfc-tune/checkpoint@1`.
    Checkpoint,
    /// A DH arm description (`fixtures/*/arm.json`), fuzzed as the `plant.chain` and
    /// `controller_model.chain` of the scenario beside it.
    Arm,
}

/// One document the fuzzer mutates.
#[derive(Clone, Debug)]
pub struct Seed {
    /// Its name (the fixture's path relative to the repository, or a description).
    pub name: String,
    /// Its kind.
    pub kind: Kind,
    /// The document (a scenario: cut to 0.1 s of simulated time).
    pub value: Value,
    /// A scenario as it is (10 s), mutated in a few cases.
    pub full: Option<Value>,
    /// For an arm: the scenario it is spliced into. For a tuning document: the scenario
    /// it is set up on.
    pub host: Option<Value>,
}

/// Why a case was rejected: the message as a user sees it, and the field it names, if the
/// error type carries one (`None`: the error type has no field, e.g. a setup mismatch).
#[derive(Clone, Debug)]
pub struct Rejection {
    /// The message.
    pub message: String,
    /// The field path the error names ("" for the document as a whole).
    pub field: Option<String>,
}

/// What happened to one case.
#[derive(Clone, Debug)]
pub enum Verdict {
    /// The loader accepted the document (and the later calls ran).
    Accepted,
    /// The loader (or a setup call) refused it.
    Rejected(Rejection),
}

fn doc_rejection(e: &DocError) -> Rejection {
    Rejection {
        message: e.to_string(),
        field: Some(e.field.clone()),
    }
}

fn tune_rejection(e: &TuneError) -> Rejection {
    Rejection {
        message: e.to_string(),
        field: match e {
            TuneError::Tuning { field, .. } => Some(field.clone()),
            _ => None,
        },
    }
}

fn ga_rejection(e: &ga::GaError) -> Rejection {
    Rejection {
        message: e.to_string(),
        field: match e {
            // "checkpoint PATH: FIELD: rule" (or "not a checkpoint file: FIELD: ...").
            ga::GaError::Checkpoint { message, .. } => Some(
                message
                    .trim_start_matches("not a checkpoint file: ")
                    .split_once(": ")
                    .map(|(f, _)| f)
                    .filter(|f| !f.starts_with("cannot ") && !f.contains(" at line "))
                    .unwrap_or("")
                    .to_string(),
            ),
            _ => None,
        },
    }
}

/// Everything the cases share: the fixtures' arms and controllers, short versions of the
/// scenarios (0.1 s, so that a case simulates quickly), and the tiny run checkpoints belong to.
pub struct Context {
    /// The documents to mutate.
    pub seeds: Vec<Seed>,
    /// Every `kind` tag of the corpus (for tag swaps).
    pub kinds: Vec<String>,
    /// Every document of the corpus (for splices).
    pub donors: Vec<Value>,
    paper: LoadedScenario,
    puma: LoadedScenario,
    paper_sfc: ControllerDoc,
    puma_sfc: ControllerDoc,
    tiny_scenario: LoadedScenario,
    tiny_tuning: LoadedTuning,
    tiny_run: TuneRun,
    default_tuning: LoadedTuning,
    /// The tiny run's checkpoint, made in-process (a seed of kind Checkpoint).
    pub checkpoint_text: String,
}

/// The repository root (`crates/fuzz/../..`).
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `scenario` with its simulated time cut to `duration` s (steady state from half of it).
pub fn shortened(scenario: &Value, duration: f64) -> Value {
    let mut s = scenario.clone();
    s["simulation"]["duration_s"] = serde_json::json!(duration);
    s["simulation"]["steady_state_start_s"] = serde_json::json!(duration / 2.0);
    s
}

fn load_value(p: &Path) -> Value {
    let mut v = sfc_json::parse(&std::fs::read_to_string(p).expect("fixture readable"))
        .unwrap_or_else(|e| panic!("fixture {} is not JSON: {e}", p.display()));
    inline_urdf(&mut v, p.parent().unwrap_or(Path::new("")));
    v
}

/// Replaces a scenario's `urdf.path` (plant and controller model) by the file's `text`, so
/// that the cases parse in-process under any source name without reading files.
fn inline_urdf(v: &mut Value, dir: &Path) {
    for part in ["plant", "controller_model"] {
        let Some(u) = v.get_mut(part).and_then(|m| m.get_mut("urdf")) else {
            continue;
        };
        let Some(path) = u.get("path").and_then(|x| x.as_str()).map(str::to_string) else {
            continue;
        };
        let text = std::fs::read_to_string(dir.join(&path)).expect("fixture URDF readable");
        if let Some(o) = u.as_object_mut() {
            o.remove("path");
            o.insert("text".into(), text.into());
        }
    }
}

fn json_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .expect("fixtures readable")
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            json_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "json") {
            out.push(p);
        }
    }
}

fn collect_kinds(v: &Value, out: &mut Vec<String>) {
    match v {
        Value::Object(m) => {
            if let Some(Value::String(k)) = m.get("kind") {
                if !out.contains(k) {
                    out.push(k.clone());
                }
            }
            m.values().for_each(|x| collect_kinds(x, out));
        }
        Value::Array(a) => a.iter().for_each(|x| collect_kinds(x, out)),
        _ => {}
    }
}

impl Context {
    /// Reads every fixture under `fixtures/`, makes the short scenarios and the tiny run's
    /// checkpoint (a 2-generation PD tune of population 4 on a 0.1 s paper scenario) in
    /// `scratch`.
    pub fn new(scratch: &Path) -> Context {
        let root = root();
        let mut files = Vec::new();
        json_files(&root.join("fixtures"), &mut files);
        let mut seeds = Vec::new();
        let mut donors = Vec::new();
        for p in &files {
            let v = load_value(p);
            let name = p.strip_prefix(&root).unwrap_or(p).display().to_string();
            let kind = match v.get("format").and_then(|f| f.as_str()) {
                Some("sfc-tune/controller@1") => Kind::Controller,
                Some("sfc-tune/scenario@1") => Kind::Scenario,
                Some("sfc-tune/tuning@1") => Kind::Tuning,
                Some("sfc-tune/checkpoint@1") => Kind::Checkpoint,
                None if v.get("links").is_some() => Kind::Arm,
                other => panic!("fixture {name}: unknown format {other:?}; teach the fuzzer"),
            };
            let dir = p.parent().unwrap();
            let host = match kind {
                Kind::Arm | Kind::Tuning => {
                    let s = dir.join("scenario.json");
                    let s = if s.exists() {
                        s
                    } else {
                        root.join("fixtures/paper/scenario.json")
                    };
                    Some(shortened(&load_value(&s), 0.1))
                }
                _ => None,
            };
            donors.push(v.clone());
            // A scenario is mutated mostly in a 0.1 s version (fast), now and then in full.
            let (value, full) = match kind {
                Kind::Scenario => (shortened(&v, 0.1), Some(v)),
                _ => (v, None),
            };
            seeds.push(Seed {
                name,
                kind,
                value,
                full,
                host,
            });
        }
        let mut kinds = Vec::new();
        donors.iter().for_each(|d| collect_kinds(d, &mut kinds));

        let scenario = |rel: &str| {
            let v = shortened(&load_value(&root.join(rel)), 0.1);
            LoadedScenario::parse(&v.to_string(), rel).expect("short fixture scenario")
        };
        let paper = scenario("fixtures/paper/scenario.json");
        let puma = scenario("fixtures/puma560/scenario.json");
        let controller =
            |rel: &str| sfc_docs::load_controller(&root.join(rel)).expect("fixture controller");
        let paper_sfc = controller("fixtures/paper/sfc-ff.json");
        let puma_sfc = controller("fixtures/puma560/sfc-ff.json");

        // The tiny run and its checkpoint.
        let tiny_scenario = scenario("fixtures/paper/scenario.json");
        let mut t: Value = serde_json::from_str(sfc_docs::default_tuning_text()).unwrap();
        t["ga"]["population"] = serde_json::json!(4);
        t["ga"]["elitism"] = serde_json::json!(1);
        t["pd"]["termination"]["max_generations"] = serde_json::json!(2);
        t["sfc"]["termination"]["max_generations"] = serde_json::json!(2);
        let tiny_text = serde_json::to_string_pretty(&t).unwrap();
        let tiny_tuning = LoadedTuning::parse(&tiny_text, "fuzz tiny tuning").expect("tiny tuning");
        let tiny_run = TuneRun::new(
            &tiny_scenario,
            &tiny_tuning,
            ControllerKind::Pd,
            &Overrides::default(),
        )
        .expect("tiny run");
        let ck = scratch.join("checkpoint.json");
        let pool = rayon_pool();
        tiny_run
            .run(
                &tiny_scenario,
                Some(&pool),
                None,
                Some((
                    1,
                    FileCheckpoint::new(&ck, "pd", tiny_run.digest(), CheckpointFile::default()),
                )),
                Vec::new(),
            )
            .expect("tiny tune");
        let checkpoint_text = std::fs::read_to_string(&ck).expect("tiny checkpoint");
        seeds.push(Seed {
            name: "checkpoint of a tiny tune (made in-process)".into(),
            kind: Kind::Checkpoint,
            value: sfc_json::parse(&checkpoint_text).unwrap(),
            full: None,
            host: None,
        });
        Context {
            seeds,
            kinds,
            donors,
            paper,
            puma,
            paper_sfc,
            puma_sfc,
            tiny_scenario,
            tiny_tuning,
            tiny_run,
            default_tuning: LoadedTuning::default_doc(),
            checkpoint_text,
        }
    }

    /// Runs one document `text` of `kind` (from `seed`), named `source` in errors, through
    /// its loader and what follows. `depth` selects the slower follow-ups: from 1, the
    /// `check` analysis of an SFC; from 2, the certificate, the figures and a simulation of
    /// a full-length scenario. The harness sets them for a fraction of the cases.
    pub fn run(&self, seed: &Seed, text: &str, source: &str, depth: u8) -> Verdict {
        let deep = depth >= 2;
        match seed.kind {
            Kind::Controller => self.controller(text, source, depth),
            Kind::Scenario => self.scenario(text, source, deep),
            Kind::Arm => {
                // The arm replaces both chains of its scenario.
                let host = seed.host.as_ref().expect("an arm has its scenario");
                let mut h = host.clone();
                h["plant"]["chain"] = Value::String("@ARM@".into());
                if h.get("controller_model").is_some() {
                    h["controller_model"]["chain"] = Value::String("@ARM@".into());
                }
                let s = h.to_string().replace("\"@ARM@\"", text);
                self.scenario(&s, source, deep)
            }
            Kind::Tuning => self.tuning(text, source, seed.host.as_ref()),
            Kind::Checkpoint => self.checkpoint(text, source),
        }
    }

    fn controller(&self, text: &str, source: &str, depth: u8) -> Verdict {
        let deep = depth >= 2;
        // `check` reads leniently; every other command strictly.
        let lenient = ControllerDoc::parse_lenient(text, source);
        let doc = match ControllerDoc::parse(text, source) {
            Ok(d) => d,
            Err(e) => return Verdict::Rejected(doc_rejection(&e)),
        };
        if let (Ok((ldoc, _)), 1..) = (&lenient, depth) {
            check_analysis(ldoc);
        }
        // Exports (the CLI puts the file name in front of their errors).
        for j in 0..=doc.joints() + 1 {
            let _ = sfc_export::fll(&doc, j);
            let _ = sfc_export::fis(&doc, j);
        }
        // The 2-DOF closed form and the PUMA's chain (RNEA): a controller of either size meets
        // its own model and the other one's joint-count refusal.
        let ff = sfc_export::Feedforward::from_scenario(&self.paper.doc).ok();
        let ff_chain = sfc_export::Feedforward::from_scenario(&self.puma.doc).ok();
        for feedforward in [None, ff, ff_chain] {
            let _ = sfc_export::c_source(
                &doc,
                &sfc_export::COptions {
                    name: "fuzz".into(),
                    float: deep,
                    feedforward,
                },
            );
        }
        if deep {
            if let ControllerBody::SfcFf(specs) = &doc.body {
                for (j, s) in specs.iter().enumerate() {
                    if let Ok(sfc) = sfc::Sfc::new(s.clone()) {
                        let _ = sfc_plot::sfc_figures(&sfc, j + 1);
                    }
                }
            }
        }
        // Build it for the arm of its size and run a short simulation.
        let built = match doc.joints() {
            2 => sfc_docs::with_plan!(&self.paper.plan, |p| simulate(p, &doc, source)),
            6 => sfc_docs::with_plan!(&self.puma.plan, |p| simulate(p, &doc, source)),
            _ => Ok(()),
        };
        if let Err(e) = built {
            return Verdict::Rejected(doc_rejection(&e));
        }
        if deep && doc.joints() == 2 {
            let _ = sfc_tuning::score_doc(&self.paper, &self.default_tuning.doc.cost, &doc);
        }
        Verdict::Accepted
    }

    fn scenario(&self, text: &str, source: &str, deep: bool) -> Verdict {
        let sc = match LoadedScenario::parse(text, source) {
            Ok(s) => s,
            Err(e) => return Verdict::Rejected(doc_rejection(&e)),
        };
        let _ = sc.display_name();
        let _ = sfc_export::Feedforward::from_scenario(&sc.doc);
        // Dynamics at the initial state, a short simulation, and a tune's setup.
        let steps = sfc_docs::with_plan!(&sc.plan, |p| p.n_steps());
        let ctrl = match sc.dof() {
            2 => Some(&self.paper_sfc),
            6 => Some(&self.puma_sfc),
            _ => None,
        };
        let pd;
        let ctrl = match ctrl {
            Some(c) => c,
            None => {
                pd = ControllerDoc::pd_ff(vec![50.0; sc.dof()], vec![5.0; sc.dof()], None, None);
                &pd
            }
        };
        sfc_docs::with_plan!(&sc.plan, |p| dynamics(p));
        if steps <= 400 || deep {
            let r = sfc_docs::with_plan!(&sc.plan, |p| simulate(p, ctrl, "fixture controller"));
            if let Err(e) = r {
                panic!("the fixture controller does not build for an accepted scenario: {e}");
            }
        }
        if sc.dof() == 2 {
            for k in [ControllerKind::Sfc, ControllerKind::Pd] {
                let _ = TuneRun::new(&sc, &self.default_tuning, k, &Overrides::default());
            }
        }
        if deep {
            certify(&sc, ctrl);
        }
        Verdict::Accepted
    }

    fn tuning(&self, text: &str, source: &str, host: Option<&Value>) -> Verdict {
        let t = match LoadedTuning::parse(text, source) {
            Ok(t) => t,
            Err(e) => return Verdict::Rejected(doc_rejection(&e)),
        };
        let parsed;
        let sc = match host {
            Some(h) => {
                parsed = LoadedScenario::parse(&h.to_string(), "fuzz host scenario")
                    .unwrap_or_else(|e| panic!("host scenario: {e}"));
                &parsed
            }
            None => &self.tiny_scenario,
        };
        for k in [ControllerKind::Sfc, ControllerKind::Pd] {
            match TuneRun::new(sc, &t, k, &Overrides::default()) {
                Ok(r) => {
                    if let Some(spec) = r.robust() {
                        if let Err(e) = r.variants(sc, spec) {
                            return Verdict::Rejected(tune_rejection(&e));
                        }
                    }
                }
                Err(e) => return Verdict::Rejected(tune_rejection(&e)),
            }
        }
        Verdict::Accepted
    }

    fn checkpoint(&self, text: &str, source: &str) -> Verdict {
        let file = match CheckpointFile::parse(text, source) {
            Ok(f) => f,
            Err(e) => return Verdict::Rejected(ga_rejection(&e)),
        };
        let r = &self.tiny_run;
        let state = match r.resume_state(&file, Path::new(source)) {
            Ok(Some(s)) => s,
            Ok(None) => return Verdict::Accepted,
            Err(e) => return Verdict::Rejected(tune_rejection(&e)),
        };
        if let Err((field, rule)) =
            ga::step::check_state(&state, r.settings(), r.encoding().bounds())
        {
            return Verdict::Rejected(Rejection {
                message: format!("checkpoint {source}: runs.pd.state.{field}: {rule}"),
                field: Some(format!("runs.pd.state.{field}")),
            });
        }
        // Continue it by one generation (the tiny run stops at 2; a later state just ends).
        let pool = rayon_pool();
        if let Err(e) = r.run(
            &self.tiny_scenario,
            Some(&pool),
            Some(state),
            None,
            Vec::new(),
        ) {
            panic!("a checkpoint that passed check_state does not resume: {e}");
        }
        let _ = &self.tiny_tuning;
        Verdict::Accepted
    }
}

/// A one-thread pool (the harness runs cases on several threads of its own).
fn rayon_pool() -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a worker thread")
}

fn simulate<P: RobotModel<N>, const N: usize>(
    plan: &SimPlan<P, N>,
    doc: &ControllerDoc,
    source: &str,
) -> Result<(), DocError> {
    let c = doc.build::<N>(source)?;
    // A failed simulation (divergence, saturation) is a result, not an input error.
    let _ = plan.run(&c);
    Ok(())
}

fn dynamics<P: RobotModel<N>, const N: usize>(plan: &SimPlan<P, N>) {
    let q = plan.config().q0;
    let qd = plan.config().qd0;
    for m in [plan.plant() as &dyn RobotModel<N>, plan.controller_model()] {
        let _ = m.mass_matrix(&q);
        let _ = m.coriolis_times_qd(&q, &qd);
        let _ = m.gravity(&q);
        let _ = m.feedforward(&q, &qd, &qd);
    }
}

/// What `sfc-tune check` computes for a controller: the sectorial conditions, the analysis
/// of each valid joint and a few evaluations of its map.
fn check_analysis(doc: &ControllerDoc) {
    if let ControllerBody::SfcFf(specs) = &doc.body {
        for s in specs {
            if sfc::check_spec(s).is_empty() {
                if let Ok(sfc) = sfc::Sfc::new(s.clone()) {
                    let _ = sfc::analysis::analyse(&sfc);
                    for (x1, x2) in [(0.0, 0.0), (10.0, -50.0), (1e300, -1e300), (-0.0, 1e-300)] {
                        let _ = sfc.phi(x1, x2);
                    }
                }
            }
        }
    }
}

/// The certificate `sfc-tune check --scenario` computes, with few samples.
fn certify(sc: &LoadedScenario, ctrl: &ControllerDoc) {
    let ControllerBody::SfcFf(specs) = &ctrl.body else {
        return;
    };
    let analyses: Vec<_> = specs
        .iter()
        .filter_map(|s| sfc::Sfc::new(s.clone()).ok())
        .map(|s| sfc::analysis::analyse(&s))
        .collect();
    if analyses.len() != sc.dof() {
        return;
    }
    let pick =
        |f: fn(&sfc::analysis::Analysis) -> f64| -> Vec<f64> { analyses.iter().map(f).collect() };
    let constants = stability::SfcConstants::from_joints(
        &pick(|a| a.constants.alpha.value),
        &pick(|a| a.constants.beta.value),
        &pick(|a| a.constants.zeta.value),
        &pick(|a| a.constants.rho.value),
    );
    let settings = stability::SamplingSettings {
        samples: 200,
        ..stability::SamplingSettings::default()
    };
    let nominal = match &sc.controller_params {
        sfc_docs::ModelParams::TwoLink(_) if sc.plan.two_link().is_none() => return,
        sfc_docs::ModelParams::TwoLink(p) => stability::NominalArm::TwoLink(p),
        sfc_docs::ModelParams::Chain(c) => stability::NominalArm::Chain(c),
    };
    let _ = sfc_docs::with_plan!(&sc.plan, |p| stability::certify(
        nominal,
        p.trajectory(),
        p.config().duration,
        &constants,
        Some(0.1),
        &settings
    ));
}
