//! `sfc_tune._native`: the Python extension module (PyO3) behind the `sfc_tune` package:
//! documents loaded and validated as the CLI loads them (errors raise `DocumentError` with the
//! CLI's messages), simulation with numpy time series, the SFC map over numpy arrays, the
//! design check, the tuner's fitness of many genomes at once (lockstep batches and rayon, the
//! GIL released), and the tuner as an ask/tell object (docs/python.md).
//!
//! Structured results cross as JSON text (`serde_json`, shortest round-trip numbers, so
//! every float arrives bit for bit) and are decoded by the Python layer; arrays cross as
//! numpy arrays.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use numpy::ndarray::{Array2, ArrayD};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayDyn, PyReadonlyArray2, PyReadonlyArrayDyn};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use robot::RobotModel;
use sfc_docs::{ControllerDoc, LoadedScenario};
use sfc_tuning::{Evaluator, LoadedProblem, LoadedTuning, Overrides, Session, TuneRun};
use sim::SimPlan;

pyo3::create_exception!(
    _native,
    DocumentError,
    PyValueError,
    "A document (controller, scenario, tuning, problem, checkpoint) is invalid or unreadable; \
     the message names the file, the field and the violated rule, as the CLI's does."
);

fn doc_err(e: impl std::fmt::Display) -> PyErr {
    DocumentError::new_err(e.to_string())
}

fn json_text(v: &impl serde::Serialize) -> PyResult<String> {
    serde_json::to_string(v).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// A scenario (`sfc-tune/scenario@1`): the arm, the trajectory and the simulation protocol,
/// validated at load.
#[pyclass(module = "sfc_tune._native", frozen)]
struct Scenario {
    /// The text, or `None` for the embedded paper scenario.
    text: Option<String>,
    loaded: LoadedScenario,
}

impl Scenario {
    /// A fresh copy of the loaded scenario (the evaluator owns its own).
    fn reload(&self) -> PyResult<LoadedScenario> {
        match &self.text {
            None => sfc_docs::load_scenario(None).map_err(doc_err),
            Some(t) => LoadedScenario::parse(t, &self.loaded.source).map_err(doc_err),
        }
    }
}

fn scenario_or_default(s: Option<&Scenario>) -> PyResult<LoadedScenario> {
    match s {
        Some(s) => s.reload(),
        None => sfc_docs::load_scenario(None).map_err(doc_err),
    }
}

#[pymethods]
impl Scenario {
    /// Reads a scenario file (relative URDF paths resolve against its folder); no path: the
    /// embedded paper scenario.
    #[staticmethod]
    #[pyo3(signature = (path=None))]
    fn load(path: Option<PathBuf>) -> PyResult<Scenario> {
        match path {
            None => Ok(Scenario {
                text: None,
                loaded: sfc_docs::load_scenario(None).map_err(doc_err)?,
            }),
            Some(p) => {
                let source = p.display().to_string();
                let text = sfc_json::read_document(&p)
                    .map_err(|e| doc_err(format!("{source}: cannot read file: {e}")))?;
                let loaded = LoadedScenario::parse(&text, &source).map_err(doc_err)?;
                Ok(Scenario {
                    text: Some(text),
                    loaded,
                })
            }
        }
    }

    /// Parses scenario text; `source` names it in errors (and is the folder URDF paths
    /// resolve against).
    #[staticmethod]
    #[pyo3(signature = (text, source="<text>".to_string()))]
    fn parse(text: String, source: String) -> PyResult<Scenario> {
        let loaded = LoadedScenario::parse(&text, &source).map_err(doc_err)?;
        Ok(Scenario {
            text: Some(text),
            loaded,
        })
    }

    /// The file name, or `<embedded paper scenario>`.
    #[getter]
    fn source(&self) -> String {
        self.loaded.source.clone()
    }

    /// SHA-256 of the canonical JSON (what provenance records).
    #[getter]
    fn digest(&self) -> String {
        self.loaded.digest.clone()
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.loaded.dof()
    }

    /// The scenario's name, else its source.
    #[getter]
    fn name(&self) -> String {
        self.loaded.display_name()
    }

    /// Things that load but look wrong (the CLI prints them on stderr).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.loaded.warnings.clone()
    }

    /// The document as JSON text.
    fn to_json(&self) -> PyResult<String> {
        json_text(&self.loaded.doc)
    }
}

/// A controller definition (`sfc-tune/controller@1`): SFC+ff or PD+ff, validated at load.
#[pyclass(module = "sfc_tune._native", frozen)]
struct Controller {
    doc: ControllerDoc,
    source: String,
}

#[pymethods]
impl Controller {
    /// Reads a controller definition file.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Controller> {
        let doc = sfc_docs::load_controller(&path).map_err(doc_err)?;
        Ok(Controller {
            doc,
            source: path.display().to_string(),
        })
    }

    /// Parses a controller definition; `source` names it in errors.
    #[staticmethod]
    #[pyo3(signature = (text, source="<text>".to_string()))]
    fn parse(text: String, source: String) -> PyResult<Controller> {
        let doc = ControllerDoc::parse(&text, &source).map_err(doc_err)?;
        Ok(Controller { doc, source })
    }

    /// `sfc_ff` or `pd_ff`.
    #[getter]
    fn kind(&self) -> &'static str {
        self.doc.kind()
    }

    /// Number of joints.
    #[getter]
    fn joints(&self) -> usize {
        self.doc.joints()
    }

    /// The definition's name, else its kind.
    #[getter]
    fn name(&self) -> String {
        self.doc.display_name()
    }

    /// Where it was read from.
    #[getter]
    fn source(&self) -> String {
        self.source.clone()
    }

    /// The definition as the CLI writes it (pretty JSON, the bytes of `tune`'s files).
    fn to_json(&self) -> String {
        self.doc.to_json_pretty()
    }
}

/// A tuning document (`sfc-tune/tuning@1`): cost, strategy, budgets, search spaces.
#[pyclass(module = "sfc_tune._native", frozen)]
struct Tuning {
    loaded: LoadedTuning,
}

#[pymethods]
impl Tuning {
    /// Reads a tuning document; no path: the embedded default.
    #[staticmethod]
    #[pyo3(signature = (path=None))]
    fn load(path: Option<PathBuf>) -> PyResult<Tuning> {
        Ok(Tuning {
            loaded: LoadedTuning::load(path.as_deref()).map_err(doc_err)?,
        })
    }

    /// Parses a tuning document; `source` names it in errors.
    #[staticmethod]
    #[pyo3(signature = (text, source="<text>".to_string()))]
    fn parse(text: String, source: String) -> PyResult<Tuning> {
        Ok(Tuning {
            loaded: LoadedTuning::parse(&text, &source).map_err(doc_err)?,
        })
    }

    /// The file name, or `<embedded default tuning>`.
    #[getter]
    fn source(&self) -> String {
        self.loaded.source.clone()
    }

    /// SHA-256 of the canonical JSON.
    #[getter]
    fn digest(&self) -> String {
        self.loaded.digest.clone()
    }

    /// The document as JSON text.
    fn to_json(&self) -> PyResult<String> {
        json_text(&self.loaded.doc)
    }
}

/// One logged simulation: (t, qd, q, tau) as flat row-major buffers and the metrics document.
struct Run {
    t: Vec<f64>,
    qd: Vec<f64>,
    q: Vec<f64>,
    tau: Vec<f64>,
    n: usize,
    metrics: String,
}

fn run_on<P: RobotModel<N>, const N: usize>(
    plan: &SimPlan<P, N>,
    sc: &LoadedScenario,
    c: &Controller,
) -> Result<Run, String> {
    let name = c.doc.display_name();
    let ctrl = c.doc.build::<N>(&c.source).map_err(|e| e.to_string())?;
    let out = plan
        .run(&ctrl)
        .map_err(|e| format!("simulation of {name} failed: {e}"))?;
    let flat =
        |v: &[robot::Vector<N>]| -> Vec<f64> { v.iter().flat_map(|x| x.iter().copied()).collect() };
    let doc = sfc_docs::MetricsDoc::new(name, sc.display_name(), out.metrics.joints.clone())
        .with_positions(sc.doc.rig.as_ref().map(|r| r.metrics_from));
    Ok(Run {
        t: out.log.t.clone(),
        qd: flat(&out.log.qd),
        q: flat(&out.log.q),
        tau: flat(&out.log.tau),
        n: N,
        metrics: serde_json::to_string(&doc).map_err(|e| e.to_string())?,
    })
}

/// Simulates `controller` on `scenario` (default: the embedded paper scenario). Returns a
/// dict: `t` (s), `q_desired`, `q` (rad) and `tau` (applied torque, N m) as numpy arrays of
/// shape (samples,) and (samples, joints), and `metrics` (the `sfc-tune/metrics@1` text).
/// A diverged simulation raises `SimulationError`.
#[pyfunction]
#[pyo3(signature = (controller, scenario=None))]
fn simulate<'py>(
    py: Python<'py>,
    controller: &Controller,
    scenario: Option<&Scenario>,
) -> PyResult<Bound<'py, PyDict>> {
    let sc = scenario_or_default(scenario)?;
    if controller.doc.joints() != sc.dof() {
        return Err(doc_err(format!(
            "{}: joints: the controller has {} joints but the scenario's arm has {} ({})",
            controller.source,
            controller.doc.joints(),
            sc.dof(),
            sc.arm_hint()
        )));
    }
    let r = py
        .detach(|| sfc_docs::with_plan!(&sc.plan, |p| run_on(p, &sc, controller)))
        .map_err(SimulationError::new_err)?;
    let rows = r.t.len();
    let shape = |v: Vec<f64>| Array2::from_shape_vec((rows, r.n), v);
    let d = PyDict::new(py);
    d.set_item("t", r.t.into_pyarray(py))?;
    let err = |e: numpy::ndarray::ShapeError| PyRuntimeError::new_err(e.to_string());
    d.set_item("q_desired", shape(r.qd).map_err(err)?.into_pyarray(py))?;
    d.set_item("q", shape(r.q).map_err(err)?.into_pyarray(py))?;
    d.set_item("tau", shape(r.tau).map_err(err)?.into_pyarray(py))?;
    d.set_item("metrics", r.metrics)?;
    Ok(d)
}

pyo3::create_exception!(
    _native,
    SimulationError,
    PyRuntimeError,
    "A simulation diverged or failed (non-finite state, step budget); the message says where."
);

/// The SFC map phi(q~, q~') of joint `joint` (1-based) of an `sfc_ff` controller, N m, at
/// every element of `e_deg` (q~, deg) and `ed_deg` (q~', deg/s), arrays of one shape.
#[pyfunction]
fn sfc_map<'py>(
    py: Python<'py>,
    controller: &Controller,
    joint: usize,
    e_deg: PyReadonlyArrayDyn<'py, f64>,
    ed_deg: PyReadonlyArrayDyn<'py, f64>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let sfc_docs::ControllerBody::SfcFf(specs) = &controller.doc.body else {
        return Err(PyValueError::new_err(format!(
            "{}: the SFC map needs an sfc_ff controller, this one is {}",
            controller.source,
            controller.doc.kind()
        )));
    };
    if joint == 0 || joint > specs.len() {
        return Err(PyValueError::new_err(format!(
            "joint {joint} does not exist: the controller has joints 1 to {}",
            specs.len()
        )));
    }
    let sfc = sfc::Sfc::new(specs[joint - 1].clone())
        .map_err(|e| doc_err(format!("{}: joint {joint}: {e}", controller.source)))?;
    let (a, b) = (e_deg.as_array(), ed_deg.as_array());
    if a.shape() != b.shape() {
        return Err(PyValueError::new_err(format!(
            "e_deg and ed_deg must have one shape, got {:?} and {:?}",
            a.shape(),
            b.shape()
        )));
    }
    let shape = a.shape().to_vec();
    let xs: Vec<f64> = a.iter().copied().collect();
    let ys: Vec<f64> = b.iter().copied().collect();
    let out: Vec<f64> = py.detach(|| xs.iter().zip(&ys).map(|(&x, &y)| sfc.phi(x, y)).collect());
    let arr =
        ArrayD::from_shape_vec(shape, out).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok(arr.into_pyarray(py))
}

/// The design report of `sfc-tune check` (`sfc-tune/check@1` as JSON text) of the controller
/// definition text `text` (read from `source`), with the certificate on `scenario`.
#[pyfunction]
#[pyo3(signature = (text, source, scenario=None, uncertainty=None, samples=None, require_certificate=false))]
fn check_json(
    py: Python<'_>,
    text: String,
    source: String,
    scenario: Option<&Scenario>,
    uncertainty: Option<f64>,
    samples: Option<usize>,
    require_certificate: bool,
) -> PyResult<String> {
    let (doc, problems) = ControllerDoc::parse_lenient(&text, &source).map_err(doc_err)?;
    if let Some(u) = uncertainty {
        if !(u.is_finite() && u > 0.0 && u < 1.0) {
            return Err(PyValueError::new_err(format!(
                "uncertainty {u}: must be a fraction in (0, 1), e.g. 0.1 for +-10 %"
            )));
        }
    }
    let mut settings = stability::SamplingSettings::default();
    if let Some(s) = samples {
        if s == 0 {
            return Err(PyValueError::new_err(
                "samples 0: at least one sample is needed",
            ));
        }
        settings.samples = s;
    }
    let sc = match scenario {
        Some(s) => Some(s.reload()?),
        None => None,
    };
    let report = py
        .detach(|| {
            sfc_docs::check_design(
                &doc,
                &problems,
                &source,
                || match sc {
                    Some(sc) => Ok(sc),
                    None => sfc_docs::load_scenario(None).map_err(|e| e.to_string()),
                },
                uncertainty,
                &settings,
                require_certificate,
            )
        })
        .map_err(doc_err)?;
    json_text(&report)
}

/// A tuning run's fitness: genomes of its search space scored as the tuner scores them.
#[pyclass(module = "sfc_tune._native", frozen)]
struct Problem {
    ev: Arc<Evaluator>,
}

fn threads_pool(threads: Option<usize>) -> PyResult<Option<rayon::ThreadPool>> {
    match threads {
        None => Ok(None),
        Some(0) => Err(PyValueError::new_err("threads must be at least 1")),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map(Some)
            .map_err(|e| PyRuntimeError::new_err(format!("cannot start the worker threads: {e}"))),
    }
}

fn rows(genomes: &PyReadonlyArray2<'_, f64>, ev: &Evaluator) -> PyResult<Vec<Vec<f64>>> {
    let a = genomes.as_array();
    let out: Vec<Vec<f64>> = a.rows().into_iter().map(|r| r.to_vec()).collect();
    for (i, g) in out.iter().enumerate() {
        ev.check_genome(g)
            .map_err(|e| PyValueError::new_err(format!("genomes[{i}]: genome {e}")))?;
    }
    if out.is_empty() && a.shape()[1] != ev.run().encoding().bounds().dim() {
        return Err(PyValueError::new_err(format!(
            "genomes: has {} columns, the problem has {} genes",
            a.shape()[1],
            ev.run().encoding().bounds().dim()
        )));
    }
    Ok(out)
}

#[pymethods]
impl Problem {
    /// The fitness of the `controller` run ("sfc" or "pd") of `tuning` (default: embedded)
    /// on `scenario` (default: the paper's), optionally joint-by-joint (`joint`, 1-based,
    /// with `base` holding the other joints). `seed`, `population` and `generations`
    /// override the tuning document's as `tune --seed --population --generations` do (they
    /// shape the [`Tuner`] of the problem, not the fitness).
    #[new]
    #[pyo3(signature = (scenario=None, tuning=None, controller="sfc", joint=None, base=None, seed=None, population=None, generations=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        scenario: Option<&Scenario>,
        tuning: Option<&Tuning>,
        controller: &str,
        joint: Option<usize>,
        base: Option<&Controller>,
        seed: Option<u64>,
        population: Option<usize>,
        generations: Option<u64>,
    ) -> PyResult<Problem> {
        if population.is_some_and(|p| !(2..=ga::MAX_POPULATION).contains(&p)) {
            return Err(PyValueError::new_err(format!(
                "population must be between 2 and {}, got {population:?}",
                ga::MAX_POPULATION
            )));
        }
        let sc = scenario_or_default(scenario)?;
        let tuning = match tuning {
            Some(t) => t.loaded.clone(),
            None => LoadedTuning::default_doc(),
        };
        let kind = match controller {
            "sfc" => sfc_tuning::ControllerKind::Sfc,
            "pd" => sfc_tuning::ControllerKind::Pd,
            other => {
                return Err(PyValueError::new_err(format!(
                    "controller must be \"sfc\" or \"pd\", got {other:?}"
                )))
            }
        };
        let overrides = Overrides {
            seed,
            population,
            generations,
            joint,
            base: base.map(|b| b.doc.clone()),
            ..Overrides::default()
        };
        let run = TuneRun::new(&sc, &tuning, kind, &overrides).map_err(doc_err)?;
        Ok(Problem {
            ev: Arc::new(Evaluator::new(run, sc).map_err(doc_err)?),
        })
    }

    /// The problem of a problem document (`sfc-tune/problem@1`), as `sfc-tune evaluate
    /// --problem` reads it.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Problem> {
        let lp = LoadedProblem::load(&path).map_err(doc_err)?;
        let run = lp.run().map_err(doc_err)?;
        Ok(Problem {
            ev: Arc::new(Evaluator::new(run, lp.scenario).map_err(doc_err)?),
        })
    }

    /// Number of genes.
    #[getter]
    fn dim(&self) -> usize {
        self.ev.run().encoding().bounds().dim()
    }

    /// Lower bounds of the genes.
    #[getter]
    fn lower<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.ev
            .run()
            .encoding()
            .bounds()
            .lo()
            .to_vec()
            .into_pyarray(py)
    }

    /// Upper bounds of the genes.
    #[getter]
    fn upper<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.ev
            .run()
            .encoding()
            .bounds()
            .hi()
            .to_vec()
            .into_pyarray(py)
    }

    /// `sfc` or `pd`.
    #[getter]
    fn controller(&self) -> &'static str {
        self.ev.run().kind().name()
    }

    /// The run digest (what checkpoints and tuned controllers record).
    #[getter]
    fn run_digest(&self) -> String {
        self.ev.run().digest().to_string()
    }

    /// What `sfc-tune evaluate --describe` prints, as JSON text.
    fn describe_json(&self) -> PyResult<String> {
        json_text(&self.ev.describe())
    }

    /// The costs of the rows of `genomes` (shape (k, dim), each inside the bounds), bit for
    /// bit the tuner's: lockstep batches in parallel, the GIL released; `threads` workers
    /// (default: all cores). Non-finite costs are `f64::MAX`.
    #[pyo3(signature = (genomes, threads=None))]
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        genomes: PyReadonlyArray2<'py, f64>,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let gs = rows(&genomes, &self.ev)?;
        let pool = threads_pool(threads)?;
        let ev = &self.ev;
        let costs = py.detach(|| ev.costs(&gs, pool.as_ref()));
        Ok(costs.into_pyarray(py))
    }

    /// One genome's cost terms and per-joint metrics on the nominal scenario, as JSON text
    /// (`{"terms": ..., "metrics": ..., "error": ...}`).
    fn score_json(&self, py: Python<'_>, genome: Vec<f64>) -> PyResult<String> {
        self.ev
            .check_genome(&genome)
            .map_err(|e| PyValueError::new_err(format!("genome {e}")))?;
        let ev = &self.ev;
        let s = py.detach(|| ev.score(&genome));
        json_text(&serde_json::json!({
            "terms": s.cost,
            "metrics": s.metrics,
            "error": s.error.map(|e| e.to_string()),
        }))
    }

    /// The controller definition a genome decodes to.
    fn decode(&self, genome: Vec<f64>) -> PyResult<Controller> {
        self.ev
            .check_genome(&genome)
            .map_err(|e| PyValueError::new_err(format!("genome {e}")))?;
        Ok(Controller {
            doc: self.ev.controller(&genome),
            source: "<decoded genome>".into(),
        })
    }
}

/// The tuner of a problem as an ask/tell object.
#[pyclass(module = "sfc_tune._native", frozen)]
struct Tuner {
    ev: Arc<Evaluator>,
    session: Mutex<Session>,
}

fn tuning_err(e: sfc_tuning::TuneError) -> PyErr {
    match e {
        sfc_tuning::TuneError::Ga(ga::GaError::AskTell(m)) => PyRuntimeError::new_err(m),
        other => doc_err(other),
    }
}

impl Tuner {
    fn lock(&self) -> PyResult<std::sync::MutexGuard<'_, Session>> {
        self.session
            .lock()
            .map_err(|_| PyRuntimeError::new_err("the tuner's state is poisoned by a panic"))
    }
}

#[pymethods]
impl Tuner {
    /// A new run of `problem`'s tuning run (its strategy, seed, budget).
    #[new]
    fn new(problem: &Problem) -> PyResult<Tuner> {
        let session = Session::new(problem.ev.run().clone(), None).map_err(tuning_err)?;
        Ok(Tuner {
            ev: problem.ev.clone(),
            session: Mutex::new(session),
        })
    }

    /// Continues the run held by checkpoint bytes (`Tuner.checkpoint()` or a file of `tune
    /// --checkpoint`); refuses a checkpoint of another setup.
    #[staticmethod]
    #[pyo3(signature = (problem, checkpoint, source="<checkpoint bytes>".to_string()))]
    fn resume(problem: &Problem, checkpoint: &[u8], source: String) -> PyResult<Tuner> {
        let text = std::str::from_utf8(checkpoint)
            .map_err(|e| doc_err(format!("{source}: not UTF-8 text: {e}")))?;
        let session =
            Session::resume(problem.ev.run().clone(), text, &source).map_err(tuning_err)?;
        Ok(Tuner {
            ev: problem.ev.clone(),
            session: Mutex::new(session),
        })
    }

    /// The genomes that need a cost next (shape (k, dim)), or `None` once the run has
    /// stopped. Asking again before telling gives the same genomes.
    fn ask<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray2<f64>>>> {
        let mut s = self.lock()?;
        let Some(g) = s.ask().map_err(tuning_err)? else {
            return Ok(None);
        };
        let dim = self.ev.run().encoding().bounds().dim();
        let flat: Vec<f64> = g.iter().flatten().copied().collect();
        let a = Array2::from_shape_vec((g.len(), dim), flat)
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        Ok(Some(a.into_pyarray(py)))
    }

    /// The costs of the genomes of the last ask, in their order.
    fn tell(&self, costs: Vec<f64>) -> PyResult<()> {
        self.lock()?.tell(&costs).map_err(tuning_err)?;
        Ok(())
    }

    /// Whether the run has stopped.
    #[getter]
    fn done(&self) -> PyResult<bool> {
        Ok(self.lock()?.done())
    }

    /// Generations so far (0 = the initial population), `None` before the first tell.
    #[getter]
    fn generation(&self) -> PyResult<Option<u64>> {
        Ok(self.lock()?.state().map(|s| s.generation))
    }

    /// Evaluations so far.
    #[getter]
    fn evaluations(&self) -> PyResult<u64> {
        Ok(self.lock()?.state().map_or(0, |s| s.evaluations))
    }

    /// The best genome and its cost so far, `None` before the first tell.
    fn best<'py>(&self, py: Python<'py>) -> PyResult<Option<(Bound<'py, PyArray1<f64>>, f64)>> {
        let s = self.lock()?;
        Ok(s.state()
            .map(|st| (st.best_genome.clone().into_pyarray(py), st.best_cost)))
    }

    /// The checkpoint file's bytes (`sfc-tune/checkpoint@1`, as `tune --checkpoint` writes
    /// it), `None` before the first tell.
    fn checkpoint<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyBytes>>> {
        let s = self.lock()?;
        match s.checkpoint() {
            None => Ok(None),
            Some(f) => Ok(Some(PyBytes::new(py, json_text(&f)?.as_bytes()))),
        }
    }

    /// The per-generation history as the CSV `tune` writes (`history-<kind>.csv`).
    fn history_csv(&self) -> PyResult<String> {
        let s = self.lock()?;
        Ok(s.state().map(sfc_tuning::history_csv).unwrap_or_default())
    }

    /// The tuned controller of a stopped run, with provenance, as `tune` writes it (checked
    /// as `tune` checks it); raises while the run goes on.
    fn result(&self, py: Python<'_>) -> PyResult<Controller> {
        let mut guard = self.lock()?;
        // `&mut` is `Send` where `&` would need `Sync` (a strategy is `Send` only).
        let s: &mut Session = &mut guard;
        let ev = &self.ev;
        let res = py
            .detach(move || s.finish(ev.scenario()))
            .map_err(tuning_err)?;
        Ok(Controller {
            doc: res.doc,
            source: "<tuned>".into(),
        })
    }

    /// Runs the rest of the search here: asks, evaluates with the problem's fitness on
    /// `threads` workers (default: all cores; the result does not depend on it), tells.
    #[pyo3(signature = (threads=None))]
    fn run(&self, py: Python<'_>, threads: Option<usize>) -> PyResult<()> {
        let pool = threads_pool(threads)?;
        let ev = &self.ev;
        let mut guard = self.lock()?;
        let s: &mut Session = &mut guard;
        py.detach(move || -> Result<(), sfc_tuning::TuneError> {
            while let Some(g) = s.ask()? {
                let g = g.to_vec();
                let costs = ev.costs(&g, pool.as_ref());
                s.tell(&costs)?;
            }
            Ok(())
        })
        .map_err(tuning_err)
    }
}

/// The extension module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("DocumentError", m.py().get_type::<DocumentError>())?;
    m.add("SimulationError", m.py().get_type::<SimulationError>())?;
    m.add_class::<Scenario>()?;
    m.add_class::<Controller>()?;
    m.add_class::<Tuning>()?;
    m.add_class::<Problem>()?;
    m.add_class::<Tuner>()?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(sfc_map, m)?)?;
    m.add_function(wrap_pyfunction!(check_json, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
