//! CMA-ES with IPOP restarts as an ask/tell [`Strategy`]: the (mu/mu_w, lambda) evolution
//! strategy with covariance matrix adaptation and cumulative step-size adaptation, with
//! the default parameters of N. Hansen, "The CMA Evolution Strategy: A Tutorial",
//! arXiv:1604.00772 (positive recombination weights), restarted with a doubled population
//! whenever a termination criterion of A. Auger and N. Hansen, "A Restart CMA Evolution
//! Strategy With Increasing Population Size", CEC 2005, fires (TolFun, TolX, ConditionCov,
//! NoEffectAxis, NoEffectCoord, Stagnation).
//!
//! **Coordinates.** The search runs in the normalised box: x = (g - lo) / (hi - lo) in
//! [0, 1]^n, so the initial step size `sigma0` is a fraction of every bound's width and the
//! genes' units do not matter.
//!
//! **Bounds (valid by construction).** A sample x_k = m + sigma B D z_k may leave the box;
//! the point evaluated (and handed out) is its repair r_k, by reflection or clamping as the
//! GA's [`BoundHandling`] does. The update then uses the evaluated point, y_k = (r_k - m) /
//! sigma, as an injected solution (Hansen 2011, "Injecting external solutions into CMA-ES"):
//! when the repair changed x_k, y_k is shortened so its Mahalanobis length ||C^-1/2 y_k||
//! is at most sqrt(n) + 2n/(n+2). So the distribution learns from what was evaluated, and
//! the new mean m + sigma sum w_i y_i, a convex combination of the old mean and points in
//! the box, stays in the box.
//!
//! **Initial population and restarts.** Generation 0 is `population` genomes drawn
//! uniformly in the box (seeds replace its first members, as for the GA); the first mean is
//! its best member. A restart (after any criterion) doubles lambda (`population_factor`),
//! draws a new mean uniformly in the box and resets sigma, C and the paths; `max_restarts`
//! (null: unlimited) ends the run ([`crate::TerminationReason::Converged`]). A generation
//! whose best and ceil(0.7 lambda)-th best costs are equal (a flat cost) multiplies sigma by
//! exp(0.2 + c_sigma / d_sigma), as in Hansen's reference code.
//!
//! The eigendecomposition of C (nalgebra's `SymmetricEigen`) is refreshed when
//! lambda / ((c1 + c_mu) n 10) generations have passed since the last one. Every random number
//! (the normal draws of `ask`, the restart means of `tell`) comes from the state's
//! `ChaCha8Rng` on the calling thread; the whole distribution is in [`GaState::strategy`].

// Index loops mirror the tutorial's vector and matrix sums.
#![allow(clippy::needless_range_loop)]

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::bounds::{BoundHandling, Bounds};
use crate::check::{invalid, too_many_genes, within};
use crate::step::{finite_or_max, GaState, Pending};
use crate::strategy::{Algorithm, Strategy, StrategyState};
use crate::GaError;

/// Settings of CMA-ES with IPOP restarts (`"algorithm": "cmaes"`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CmaesSettings {
    /// Initial population lambda (>= 4); `null`: Hansen's default 4 + floor(3 ln n).
    #[serde(default)]
    pub population: Option<usize>,
    /// Initial step size in the normalised box (every bound's width is 1), in (0, 1]; 0.3
    /// (Hansen: about a quarter to a third of the search interval).
    #[serde(default = "sigma0")]
    pub sigma0: f64,
    /// Factor of the population at each restart, >= 1; 2 (IPOP, Auger and Hansen 2005).
    #[serde(default = "two")]
    pub population_factor: f64,
    /// Restarts allowed (null: unlimited, until the budget ends the run).
    #[serde(default)]
    pub max_restarts: Option<u32>,
    /// Repair of samples outside the box (the point evaluated and learnt from).
    #[serde(default)]
    pub bound_handling: BoundHandling,
    /// TolFun: restart when the best costs of the last 10 + ceil(30 n / lambda) generations
    /// and all costs of the current one span less than this; 1e-12.
    #[serde(default = "tol_fun")]
    pub tol_fun: f64,
    /// TolX: restart when sigma times every p_c component and every sqrt(C_ii) is below this
    /// times sigma0; 1e-12.
    #[serde(default = "tol_x")]
    pub tol_x: f64,
    /// ConditionCov: restart when the condition number of C exceeds this; 1e14.
    #[serde(default = "max_condition")]
    pub max_condition: f64,
}

fn sigma0() -> f64 {
    0.3
}
fn two() -> f64 {
    2.0
}
fn tol_fun() -> f64 {
    1e-12
}
fn tol_x() -> f64 {
    1e-12
}
fn max_condition() -> f64 {
    1e14
}

impl Default for CmaesSettings {
    fn default() -> Self {
        CmaesSettings {
            population: None,
            sigma0: sigma0(),
            population_factor: two(),
            max_restarts: None,
            bound_handling: BoundHandling::Reflect,
            tol_fun: tol_fun(),
            tol_x: tol_x(),
            max_condition: max_condition(),
        }
    }
}

impl CmaesSettings {
    /// The initial population for a genome of `dim` genes: `population`, or 4 + floor(3 ln n).
    pub fn initial_population(&self, dim: usize) -> usize {
        self.population
            .unwrap_or(4 + (3.0 * (dim.max(1) as f64).ln()).floor() as usize)
    }

    /// Checks the settings; errors name the field (`cmaes.sigma0`).
    pub fn validate(&self) -> Result<(), GaError> {
        if let Some(p) = self.population {
            if !(4..=crate::MAX_POPULATION).contains(&p) {
                return Err(invalid(
                    "cmaes.population",
                    format!(
                        "must be in 4..={} (ga::MAX_POPULATION), got {p}",
                        crate::MAX_POPULATION
                    ),
                ));
            }
        }
        if !(self.sigma0.is_finite() && self.sigma0 > 0.0 && self.sigma0 <= 1.0) {
            return Err(invalid(
                "cmaes.sigma0",
                format!(
                    "must be in (0, 1] (the box is normalised to [0, 1]), got {}",
                    self.sigma0
                ),
            ));
        }
        within("cmaes.population_factor", self.population_factor, "[1, 10]")?;
        for (field, v) in [("cmaes.tol_fun", self.tol_fun), ("cmaes.tol_x", self.tol_x)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(invalid(field, format!("must be finite and >= 0, got {v}")));
            }
        }
        if !(self.max_condition.is_finite() && self.max_condition > 1.0) {
            return Err(invalid(
                "cmaes.max_condition",
                format!("must be finite and > 1, got {}", self.max_condition),
            ));
        }
        Ok(())
    }
}

/// One restart of the run, as recorded in [`CmaesState::restarts`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Restart {
    /// The run's generation after which it restarted.
    pub generation: u64,
    /// The criterion that fired (`tol_fun`, `tol_x`, `condition`, `no_effect_axis`,
    /// `no_effect_coord`, `stagnation`, `numerics`).
    pub reason: String,
    /// The population after the restart.
    pub lambda: usize,
}

/// CMA-ES's distribution and bookkeeping (in [`GaState::strategy`]); vectors and matrices
/// in normalised coordinates, matrices row-major n x n.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CmaesState {
    /// Current population lambda (the next ask hands out this many).
    pub lambda: usize,
    /// Mean m.
    pub mean: Vec<f64>,
    /// Step size sigma.
    pub sigma: f64,
    /// Covariance matrix C.
    pub cov: Vec<f64>,
    /// Evolution path of C, p_c.
    pub path_c: Vec<f64>,
    /// Evolution path of sigma, p_sigma.
    pub path_sigma: Vec<f64>,
    /// Eigenvectors of C as columns (B).
    pub eigenvectors: Vec<f64>,
    /// Square roots of C's eigenvalues (D).
    pub eigen_sqrt: Vec<f64>,
    /// Generations since this restart began.
    pub restart_generation: u64,
    /// `restart_generation` at the last eigendecomposition.
    pub eigen_generation: u64,
    /// Best cost of each generation since this restart (the last 20,000 at most).
    pub best_history: Vec<f64>,
    /// Median cost of each generation since this restart (the last 20,000 at most).
    pub median_history: Vec<f64>,
    /// The restarts so far.
    pub restarts: Vec<Restart>,
    /// Set when a criterion fired and no restart is left.
    pub finished: bool,
}

/// Longest history kept for TolFun and Stagnation.
const HISTORY_CAP: usize = 20_000;

/// Strategy parameters of a population (Hansen's tutorial, table 1, positive weights).
struct Params {
    mu: usize,
    weights: Vec<f64>,
    mueff: f64,
    cs: f64,
    ds: f64,
    cc: f64,
    c1: f64,
    cmu: f64,
    chi_n: f64,
}

impl Params {
    fn new(n: usize, lambda: usize) -> Params {
        let nf = n as f64;
        let mu = lambda / 2;
        let raw: Vec<f64> = (1..=mu)
            .map(|i| ((lambda as f64 + 1.0) / 2.0).ln() - (i as f64).ln())
            .collect();
        let s: f64 = raw.iter().sum();
        let weights: Vec<f64> = raw.iter().map(|w| w / s).collect();
        let mueff = 1.0 / weights.iter().map(|w| w * w).sum::<f64>();
        let cs = (mueff + 2.0) / (nf + mueff + 5.0);
        let ds = 1.0 + 2.0 * (((mueff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + cs;
        let cc = (4.0 + mueff / nf) / (nf + 4.0 + 2.0 * mueff / nf);
        let c1 = 2.0 / ((nf + 1.3).powi(2) + mueff);
        let cmu = (1.0 - c1).min(2.0 * (mueff - 2.0 + 1.0 / mueff) / ((nf + 2.0).powi(2) + mueff));
        let chi_n = nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf));
        Params {
            mu,
            weights,
            mueff,
            cs,
            ds,
            cc,
            c1,
            cmu,
            chi_n,
        }
    }
}

/// The CMA-ES generation step: settings and one generation's buffers, no problem and no
/// loop. The protocol is [`Strategy`]'s.
pub struct CmaesStep {
    bounds: Bounds,
    settings: CmaesSettings,
    lambda0: usize,
    max_lambda: usize,
    seed: u64,
    seeds: Vec<Vec<f64>>,
    rng: ChaCha8Rng,
    /// Evaluated points, genes (handed out).
    genomes: Vec<Vec<f64>>,
    /// Evaluated points, normalised.
    points: Vec<Vec<f64>>,
    /// Whether the repair changed each sample.
    repaired: Vec<bool>,
    sorted: Vec<f64>,
    pending: Pending,
}

impl CmaesStep {
    /// CMA-ES-IPOP with `settings` on `bounds`; `seed` seeds the run's `ChaCha8Rng`.
    pub fn new(bounds: Bounds, settings: &CmaesSettings, seed: u64) -> Result<CmaesStep, GaError> {
        settings.validate()?;
        let n = bounds.dim();
        let lambda0 = settings.initial_population(n).max(4);
        let cap = crate::MAX_POPULATION.min(crate::MAX_POPULATION_GENES / n.max(1));
        if lambda0 > cap {
            return Err(too_many_genes("cmaes.population", lambda0, n));
        }
        let max_lambda = match settings.max_restarts {
            Some(r) => {
                let mut l = lambda0;
                for _ in 0..r {
                    l = next_lambda(l, settings.population_factor, cap);
                }
                l
            }
            None => cap,
        };
        Ok(CmaesStep {
            bounds,
            settings: settings.clone(),
            lambda0,
            max_lambda,
            seed,
            seeds: Vec::new(),
            rng: ChaCha8Rng::seed_from_u64(seed),
            genomes: Vec::new(),
            points: Vec::new(),
            repaired: Vec::new(),
            sorted: Vec::new(),
            pending: Pending::Nothing,
        })
    }

    fn cma<'s>(&self, state: &'s GaState) -> Result<&'s CmaesState, GaError> {
        match &state.strategy {
            Some(StrategyState::Cmaes(c)) => Ok(c),
            _ => Err(GaError::StateMismatch(
                "strategy: a CMA-ES run needs its distribution (kind \"cmaes\")".into(),
            )),
        }
    }

    fn normalise(&self, g: &[f64]) -> Vec<f64> {
        g.iter()
            .zip(self.bounds.lo().iter().zip(self.bounds.hi()))
            .map(|(&x, (&l, &h))| ((x - l) / (h - l)).clamp(0.0, 1.0))
            .collect()
    }

    /// A fresh distribution at the genome `best` (in genes) with the initial population and
    /// `sigma0`: the start of a run (at the initial population's best) and of SHADE's polish
    /// (docs/tuning.md §8.12).
    pub(crate) fn start_at(&self, best: &[f64]) -> CmaesState {
        self.fresh(self.normalise(best), self.lambda0, Vec::new())
    }

    /// A fresh distribution at `mean` for `lambda`.
    fn fresh(&self, mean: Vec<f64>, lambda: usize, restarts: Vec<Restart>) -> CmaesState {
        let n = mean.len();
        let mut eye = vec![0.0; n * n];
        for i in 0..n {
            eye[i * n + i] = 1.0;
        }
        CmaesState {
            lambda,
            mean,
            sigma: self.settings.sigma0,
            cov: eye.clone(),
            path_c: vec![0.0; n],
            path_sigma: vec![0.0; n],
            eigenvectors: eye,
            eigen_sqrt: vec![1.0; n],
            restart_generation: 0,
            eigen_generation: 0,
            best_history: Vec::new(),
            median_history: Vec::new(),
            restarts,
            finished: false,
        }
    }

    /// The criterion that ends this restart, if any (Auger and Hansen 2005).
    fn criterion(&self, c: &CmaesState, costs_sorted: &[f64]) -> Option<&'static str> {
        let n = c.mean.len();
        let lambda = c.lambda as f64;
        let g = c.restart_generation;
        if !(c.sigma.is_finite() && c.sigma > 0.0)
            || c.cov.iter().any(|v| !v.is_finite())
            || c.mean.iter().any(|v| !v.is_finite())
        {
            return Some("numerics");
        }
        // TolFun.
        let k = 10 + (30.0 * n as f64 / lambda).ceil() as usize;
        if c.best_history.len() >= k {
            let recent = &c.best_history[c.best_history.len() - k..];
            let hi = recent
                .iter()
                .chain(costs_sorted)
                .copied()
                .fold(f64::NEG_INFINITY, f64::max);
            let lo = recent
                .iter()
                .chain(costs_sorted)
                .copied()
                .fold(f64::INFINITY, f64::min);
            if hi - lo < self.settings.tol_fun {
                return Some("tol_fun");
            }
        }
        // TolX.
        let tolx = self.settings.tol_x * self.settings.sigma0;
        if (0..n)
            .all(|i| c.sigma * c.path_c[i].abs() < tolx && c.sigma * c.cov[i * n + i].sqrt() < tolx)
        {
            return Some("tol_x");
        }
        // ConditionCov.
        let dmax = c.eigen_sqrt.iter().copied().fold(0.0, f64::max);
        let dmin = c.eigen_sqrt.iter().copied().fold(f64::INFINITY, f64::min);
        if dmin <= 0.0 || (dmax / dmin).powi(2) > self.settings.max_condition {
            return Some("condition");
        }
        // NoEffectAxis: 0.1 sigma along principal axis g mod n does not move the mean.
        let i = (g % n as u64) as usize;
        if (0..n).all(|k| {
            let m = c.mean[k];
            m + 0.1 * c.sigma * c.eigen_sqrt[i] * c.eigenvectors[k * n + i] == m
        }) {
            return Some("no_effect_axis");
        }
        // NoEffectCoord: 0.2 sigma sqrt(C_ii) in a coordinate does not move the mean.
        if (0..n).any(|k| {
            let m = c.mean[k];
            m + 0.2 * c.sigma * c.cov[k * n + k].sqrt() == m
        }) {
            return Some("no_effect_coord");
        }
        // Stagnation: over the last 20 % of the generations (at least 120 + 30 n / lambda),
        // the median of the most recent 30 % of the best and of the median costs is not
        // better than the median of the first 30 %.
        let len = c.best_history.len();
        let window = ((0.2 * g as f64) as usize)
            .max(120 + (30.0 * n as f64 / lambda) as usize)
            .min(HISTORY_CAP);
        if len >= window {
            let stuck = |h: &[f64]| {
                let w = &h[len - window..];
                let q = (0.3 * window as f64).ceil() as usize;
                median(&w[window - q..]) >= median(&w[..q])
            };
            if stuck(&c.best_history) && stuck(&c.median_history) {
                return Some("stagnation");
            }
        }
        None
    }
}

/// The population after a restart: lambda x factor (rounded, at least lambda + 1), at most
/// `cap`.
fn next_lambda(lambda: usize, factor: f64, cap: usize) -> usize {
    let l = ((lambda as f64) * factor).round() as usize;
    l.max(lambda + usize::from(factor > 1.0)).min(cap)
}

fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    crate::step::median_of_sorted(&s)
}

/// Eigendecomposition of the symmetrised `cov` (n x n): (B as columns row-major, sqrt of
/// the eigenvalues, floored at 1e-300).
fn eigen(cov: &[f64], n: usize) -> (Vec<f64>, Vec<f64>) {
    let m = nalgebra::DMatrix::from_fn(n, n, |i, j| 0.5 * (cov[i * n + j] + cov[j * n + i]));
    let e = nalgebra::SymmetricEigen::new(m);
    let mut b = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            b[i * n + j] = e.eigenvectors[(i, j)];
        }
    }
    let d = e
        .eigenvalues
        .iter()
        .map(|&l| l.max(1e-300).sqrt())
        .collect();
    (b, d)
}

impl Strategy for CmaesStep {
    fn algorithm(&self) -> Algorithm {
        Algorithm::Cmaes
    }

    fn describe(&self) -> String {
        let s = &self.settings;
        format!(
            "cmaes(ipop,sigma0={:?},population_factor={:?},max_restarts={:?},bounds={:?},tol_fun={:?},tol_x={:?},max_condition={:?},coordinates=normalised);population={};{}",
            s.sigma0,
            s.population_factor,
            s.max_restarts,
            s.bound_handling,
            s.tol_fun,
            s.tol_x,
            s.max_condition,
            self.lambda0,
            crate::step::describe_run(self.seed, &self.bounds)
        )
    }

    fn bounds(&self) -> &Bounds {
        &self.bounds
    }

    fn initial_len(&self) -> usize {
        self.lambda0
    }

    fn max_batch_len(&self) -> usize {
        self.max_lambda
    }

    fn batch_len(&self, state: &GaState) -> usize {
        match &state.strategy {
            Some(StrategyState::Cmaes(c)) => c.lambda,
            _ => self.lambda0,
        }
    }

    fn set_seeds(&mut self, seeds: Vec<Vec<f64>>) -> Result<(), GaError> {
        crate::strategy::check_seeds(&seeds, self.lambda0, &self.bounds)?;
        self.seeds = seeds;
        Ok(())
    }

    fn ask_initial(&mut self) -> &[Vec<f64>] {
        self.genomes = vec![vec![0.0; self.bounds.dim()]; self.lambda0];
        crate::step::initial_population(
            &mut self.rng,
            self.seed,
            &mut self.genomes,
            &self.seeds,
            |rng, genomes| crate::step::sample_uniform(&self.bounds, rng, genomes),
        );
        self.pending = Pending::Initial;
        &self.genomes
    }

    fn tell_initial(&mut self, costs: &[f64]) -> Result<GaState, GaError> {
        self.pending.check_initial(costs.len(), self.lambda0)?;
        let mut state =
            crate::step::initial_state(self.genomes.clone(), costs, &mut self.sorted, &self.rng);
        // The first mean is the initial population's best member.
        let cma = self.start_at(&state.best_genome);
        state.strategy = Some(StrategyState::Cmaes(cma));
        self.pending = Pending::Nothing;
        Ok(state)
    }

    fn ask(&mut self, state: &GaState) -> Result<&[Vec<f64>], GaError> {
        let n = self.bounds.dim();
        let c = self.cma(state)?.clone();
        if c.mean.len() != n {
            return Err(GaError::StateMismatch(format!(
                "strategy.mean: has {} coordinates, the genome {n}",
                c.mean.len()
            )));
        }
        self.rng.clone_from(&state.rng);
        let l = c.lambda;
        self.genomes.resize(l, vec![0.0; n]);
        self.points.resize(l, vec![0.0; n]);
        self.repaired.resize(l, false);
        let unit = Bounds::new(vec![0.0; n], vec![1.0; n]).expect("the unit box is valid");
        let mut z = vec![0.0; n];
        for k in 0..l {
            for zi in z.iter_mut() {
                *zi = StandardNormal.sample(&mut self.rng);
            }
            let x = &mut self.points[k];
            for i in 0..n {
                let mut y = 0.0;
                for j in 0..n {
                    y += c.eigenvectors[i * n + j] * c.eigen_sqrt[j] * z[j];
                }
                x[i] = c.mean[i] + c.sigma * y;
            }
            let before = x.clone();
            unit.repair(x, self.settings.bound_handling);
            self.repaired[k] = before != *x;
        }
        for k in 0..l {
            let (x, g) = (&self.points[k], &mut self.genomes[k]);
            for (i, o) in g.iter_mut().enumerate() {
                let (lo, hi) = (self.bounds.lo()[i], self.bounds.hi()[i]);
                *o = (lo + x[i] * (hi - lo)).clamp(lo, hi);
            }
        }
        self.pending = Pending::Generation(state.generation);
        Ok(&self.genomes)
    }

    fn tell(&mut self, state: &mut GaState, costs: &[f64]) -> Result<(), GaError> {
        self.pending.check_tell(state.generation)?;
        let mut c = self.cma(state)?.clone();
        let (n, l) = (self.bounds.dim(), c.lambda);
        crate::step::check_batch(costs.len(), l)?;
        let costs: Vec<f64> = costs.iter().map(|&x| finite_or_max(x)).collect();
        let mut order = Vec::with_capacity(l);
        crate::step::sort_by_cost(&mut order, &costs);
        let p = Params::new(n, l);
        // y_k = (r_k - m) / sigma, shortened for repaired samples (injection).
        let bd_inv = |y: &[f64], out: &mut [f64]| {
            // C^{-1/2} y = B D^{-1} B^T y.
            let mut t = vec![0.0; n];
            for j in 0..n {
                let mut s = 0.0;
                for i in 0..n {
                    s += c.eigenvectors[i * n + j] * y[i];
                }
                t[j] = s / c.eigen_sqrt[j];
            }
            for i in 0..n {
                let mut s = 0.0;
                for j in 0..n {
                    s += c.eigenvectors[i * n + j] * t[j];
                }
                out[i] = s;
            }
        };
        let cap = (n as f64).sqrt() + 2.0 * n as f64 / (n as f64 + 2.0);
        let mut ys: Vec<Vec<f64>> = Vec::with_capacity(p.mu);
        let mut tmp = vec![0.0; n];
        for &k in order.iter().take(p.mu) {
            let mut y: Vec<f64> = (0..n)
                .map(|i| (self.points[k][i] - c.mean[i]) / c.sigma)
                .collect();
            if self.repaired[k] {
                bd_inv(&y, &mut tmp);
                let norm = tmp.iter().map(|v| v * v).sum::<f64>().sqrt();
                if norm > cap {
                    let s = cap / norm;
                    for v in &mut y {
                        *v *= s;
                    }
                }
            }
            ys.push(y);
        }
        let mut yw = vec![0.0; n];
        for (y, w) in ys.iter().zip(&p.weights) {
            for i in 0..n {
                yw[i] += w * y[i];
            }
        }
        for i in 0..n {
            c.mean[i] = (c.mean[i] + c.sigma * yw[i]).clamp(0.0, 1.0);
        }
        bd_inv(&yw, &mut tmp);
        let a = (p.cs * (2.0 - p.cs) * p.mueff).sqrt();
        for i in 0..n {
            c.path_sigma[i] = (1.0 - p.cs) * c.path_sigma[i] + a * tmp[i];
        }
        let ps_norm = c.path_sigma.iter().map(|v| v * v).sum::<f64>().sqrt();
        let gen1 = (c.restart_generation + 1) as f64;
        let hs = ps_norm / (1.0 - (1.0 - p.cs).powf(2.0 * gen1)).sqrt()
            < (1.4 + 2.0 / (n as f64 + 1.0)) * p.chi_n;
        let hsig = if hs { 1.0 } else { 0.0 };
        let b = (p.cc * (2.0 - p.cc) * p.mueff).sqrt();
        for i in 0..n {
            c.path_c[i] = (1.0 - p.cc) * c.path_c[i] + hsig * b * yw[i];
        }
        let delta = (1.0 - hsig) * p.cc * (2.0 - p.cc);
        let keep = 1.0 - p.c1 - p.cmu + p.c1 * delta;
        for i in 0..n {
            for j in 0..n {
                let mut rank_mu = 0.0;
                for (y, w) in ys.iter().zip(&p.weights) {
                    rank_mu += w * y[i] * y[j];
                }
                c.cov[i * n + j] =
                    keep * c.cov[i * n + j] + p.c1 * c.path_c[i] * c.path_c[j] + p.cmu * rank_mu;
            }
        }
        c.sigma *= ((p.cs / p.ds) * (ps_norm / p.chi_n - 1.0)).min(1.0).exp();
        let flat_k = ((0.7 * l as f64).ceil() as usize).clamp(1, l) - 1;
        if costs[order[0]] == costs[order[flat_k]] {
            c.sigma *= (0.2 + p.cs / p.ds).exp();
        }
        c.sigma = c.sigma.min(1e3);
        c.restart_generation += 1;
        let every = ((l as f64 / ((p.c1 + p.cmu) * n as f64 * 10.0)).floor() as u64).max(1);
        if c.restart_generation - c.eigen_generation >= every {
            let (bm, d) = eigen(&c.cov, n);
            c.eigenvectors = bm;
            c.eigen_sqrt = d;
            c.eigen_generation = c.restart_generation;
        }
        let sorted_costs: Vec<f64> = order.iter().map(|&k| costs[k]).collect();
        c.best_history.push(sorted_costs[0]);
        c.median_history.push(median(&sorted_costs));
        if c.best_history.len() > HISTORY_CAP {
            c.best_history.remove(0);
            c.median_history.remove(0);
        }
        // Commit the generation to the common state.
        state.population.resize(l, vec![0.0; n]);
        for (p, g) in state.population.iter_mut().zip(&self.genomes) {
            p.clone_from(g);
        }
        state.costs.clone_from(&costs);
        std::mem::swap(&mut state.rng, &mut self.rng);
        if let Some(why) = self.criterion(&c, &sorted_costs) {
            let done = self
                .settings
                .max_restarts
                .is_some_and(|r| c.restarts.len() as u32 >= r);
            if done {
                c.finished = true;
            } else {
                let cap = crate::MAX_POPULATION.min(crate::MAX_POPULATION_GENES / n.max(1));
                let lambda = next_lambda(l, self.settings.population_factor, cap);
                let mean: Vec<f64> = (0..n).map(|_| state.rng.gen::<f64>()).collect();
                let mut restarts = std::mem::take(&mut c.restarts);
                restarts.push(Restart {
                    generation: state.generation + 1,
                    reason: why.to_string(),
                    lambda,
                });
                c = self.fresh(mean, lambda, restarts);
            }
        }
        state.strategy = Some(StrategyState::Cmaes(c));
        crate::strategy::record_generation(state, l, &mut self.sorted);
        self.pending = Pending::Nothing;
        Ok(())
    }

    fn check_state(&self, state: &GaState) -> Result<(), (String, String)> {
        crate::strategy::check_common(state, &self.bounds, None)?;
        let fail = |field: &str, rule: String| Err((field.to_string(), rule));
        let Some(StrategyState::Cmaes(c)) = &state.strategy else {
            return fail(
                "strategy",
                "must hold the CMA-ES state (kind \"cmaes\")".into(),
            );
        };
        let n = self.bounds.dim();
        if !(4..=self.max_lambda.max(self.lambda0)).contains(&c.lambda) {
            return fail(
                "strategy.lambda",
                format!("must be in 4..={}, got {}", self.max_lambda, c.lambda),
            );
        }
        for (field, v, len) in [
            ("strategy.mean", &c.mean, n),
            ("strategy.path_c", &c.path_c, n),
            ("strategy.path_sigma", &c.path_sigma, n),
            ("strategy.eigen_sqrt", &c.eigen_sqrt, n),
            ("strategy.cov", &c.cov, n * n),
            ("strategy.eigenvectors", &c.eigenvectors, n * n),
        ] {
            if v.len() != len {
                return fail(field, format!("must have {len} values, got {}", v.len()));
            }
            if let Some(k) = v.iter().position(|x| !x.is_finite()) {
                return fail(&format!("{field}[{k}]"), "must be finite".into());
            }
        }
        if let Some(k) = c.mean.iter().position(|x| !(0.0..=1.0).contains(x)) {
            return fail(
                &format!("strategy.mean[{k}]"),
                "must lie in the normalised box [0, 1]".into(),
            );
        }
        if !(c.sigma.is_finite() && c.sigma > 0.0) {
            return fail("strategy.sigma", "must be finite and > 0".into());
        }
        if c.best_history.len() != c.median_history.len()
            || c.best_history.len() as u64 > c.restart_generation
        {
            return fail(
                "strategy.best_history",
                "must have one best and one median per generation of this restart".into(),
            );
        }
        if c.eigen_generation > c.restart_generation {
            return fail(
                "strategy.eigen_generation",
                "must not be after restart_generation".into(),
            );
        }
        Ok(())
    }

    fn finished(&self, state: &GaState) -> bool {
        matches!(&state.strategy, Some(StrategyState::Cmaes(c)) if c.finished)
    }
}
