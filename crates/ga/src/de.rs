//! Differential evolution as an ask/tell [`Strategy`]: classic rand/1/bin (Storn and Price
//! 1997) and SHADE (Tanabe and Fukunaga 2013), i.e. current-to-pbest/1/bin with an external
//! archive of replaced parents (JADE, Zhang and Sanderson 2009) and success-history
//! adaptation of the scale factor F and the crossover rate CR.
//!
//! One generation: for every member x_i of the population build a mutant v_i, cross it with
//! x_i into a trial u_i (binomial crossover: each gene from v_i with probability CR_i, one
//! gene j_rand always), repair the genes that left the box (JADE's rule: halfway between the
//! parent's gene and the violated bound, so every trial lies inside by construction), hand
//! out the trials ([`DeStep::ask`]); then keep u_i if f(u_i) <= f(x_i) ([`DeStep::tell`]).
//!
//! - rand/1: v_i = x_r1 + F (x_r2 - x_r3), r1, r2, r3 distinct and not i; F and CR fixed.
//! - current-to-pbest/1 (SHADE): v_i = x_i + F_i (x_pbest - x_i) + F_i (x_r1 - x_r2), x_pbest
//!   uniform among the ceil-rounded p_i NP best (p_i uniform in [2/NP, p_max]), x_r1 from the
//!   population, x_r2 from the population and the archive, all distinct and not i. Per
//!   member, r uniform in 0..H picks a memory slot: CR_i ~ N(M_CR[r], 0.1) clipped to [0, 1],
//!   F_i ~ Cauchy(M_F[r], 0.1) redrawn while <= 0 and cut at 1. Parents beaten strictly go to
//!   the archive (kept at archive_rate x NP members by removing random ones); the successful
//!   F and CR update one memory slot per generation (cyclically) to their Lehmer mean
//!   (F) and arithmetic mean (CR), weighted by the cost improvements.
//!
//! Options of SHADE (docs/tuning.md §8.12): L-SHADE's linear population size reduction
//! (Tanabe and Fukunaga 2014; `min_population`, the budget from [`Strategy::set_budget`] or
//! `schedule_evaluations`), an initial population per gene, Latin hypercube initialisation,
//! a final CMA-ES polish from the best genome ([`PolishSettings`]), and jSO's rules (Brest,
//! Maučec and Bošković 2017: weighted mutation, decreasing p, CR floors, an F cap, a fixed
//! memory slot, averaged memory updates; [`JsoSettings`]).
//!
//! Every random number is drawn on the calling thread from the state's `ChaCha8Rng` (the
//! trials in `ask`, the archive's removals in `tell`), so a seeded run is the same for any
//! number of threads; the archive and memories are in [`GaState::strategy`] and checkpointed.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::bounds::Bounds;
use crate::check::{at_most, count_within, genes_within, invalid, within};
use crate::cmaes::{CmaesSettings, CmaesStep};
use crate::step::{finite_or_max, GaState, Pending};
use crate::strategy::{Algorithm, Strategy, StrategyState};
use crate::GaError;

/// Settings of classic DE, rand/1/bin (`"algorithm": "de"`; Storn and Price 1997).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DeSettings {
    /// Population size NP (>= 4); `null`: the GA's `population`.
    #[serde(default)]
    pub population: Option<usize>,
    /// Scale factor F of the difference vector, in (0, 2]; 0.5 (Storn and Price).
    #[serde(default = "half")]
    pub f: f64,
    /// Crossover rate CR in [0, 1]; 0.9 (Storn and Price's choice for non-separable
    /// problems).
    #[serde(default = "point_nine")]
    pub cr: f64,
}

impl Default for DeSettings {
    fn default() -> Self {
        DeSettings {
            population: None,
            f: 0.5,
            cr: 0.9,
        }
    }
}

/// Settings of SHADE (`"algorithm": "shade"`; Tanabe and Fukunaga 2013).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ShadeSettings {
    /// Population size NP (>= 4); `null`: `population_per_gene` x genes if that is set, else
    /// the GA's `population`.
    #[serde(default)]
    pub population: Option<usize>,
    /// NP as a multiple of the genome's dimension n, NP = max(4, round(r n)) (L-SHADE's
    /// r^N_init, 18 in Tanabe and Fukunaga 2014), used when `population` is `null`; `null`:
    /// not used. docs/tuning.md §8.12.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub population_per_gene: Option<f64>,
    /// NP as a power of the budget B (evaluations, `schedule_evaluations` or else the run's
    /// `termination.max_evaluations`), [`BudgetPopulation`], used when `population` is
    /// `null` (not together with `population_per_gene`); `null`: not used. docs/tuning.md
    /// §8.12.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub population_budget: Option<BudgetPopulation>,
    /// Largest greedy fraction p_max of current-to-pbest/1, in (0, 1]; 0.2 (SHADE draws
    /// p_i uniformly in [2/NP, 0.2]; a p_max below 2/NP acts as 2/NP).
    #[serde(default = "point_two")]
    pub p_max: f64,
    /// Archive size as a multiple of NP, >= 0 (0: no archive); 1 (JADE, SHADE).
    #[serde(default = "one")]
    pub archive_rate: f64,
    /// Number H of success-history memory slots, >= 1; 6 (the setting of L-SHADE, Tanabe and
    /// Fukunaga 2014; SHADE 2013 used H = NP).
    #[serde(default = "six")]
    pub memory_size: usize,
    /// Initial value of every M_F slot, in (0, 1]; 0.5.
    #[serde(default = "half")]
    pub initial_f: f64,
    /// Initial value of every M_CR slot, in [0, 1]; 0.5.
    #[serde(default = "half")]
    pub initial_cr: f64,
    /// L-SHADE's linear population size reduction (Tanabe and Fukunaga 2014): after every
    /// generation the population shrinks to round(NP + (min_population - NP) x
    /// evaluations / budget) by dropping its worst members, down to this size (>= 4, at most
    /// the population); `null`: no reduction (SHADE). docs/tuning.md §8.12.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_population: Option<usize>,
    /// The budget (evaluations) that the reduction schedule and the polish's start refer
    /// to; `null`: the run's `termination.max_evaluations`, which a run with
    /// `min_population` or `polish` then needs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub schedule_evaluations: Option<u64>,
    /// A final local phase: CMA-ES from the best genome found, for the rest of the budget
    /// once `polish.at` of it is spent; `null`: none. docs/tuning.md §8.12.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub polish: Option<PolishSettings>,
    /// How the initial population is drawn: `"uniform"` (default, every gene uniform in its
    /// bounds) or `"latin_hypercube"` (every gene's range cut into NP equal strata, one
    /// member in each, the strata paired at random).
    #[serde(default, skip_serializing_if = "Initialisation::is_uniform")]
    pub initialisation: Initialisation,
    /// jSO's rules (Brest, Maučec and Bošković, CEC 2017), each switchable ([`JsoSettings`];
    /// `{}`: all of them); `null`: none (SHADE's rules). They follow the budget, as the
    /// reduction does. docs/tuning.md §8.12.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub jso: Option<JsoSettings>,
}

/// The initial population as a function of the budget ([`ShadeSettings::population_budget`]):
/// NP_0 = max(4, round(coefficient x B^exponent)), times the number of genes n when
/// `per_gene`, B the budget in evaluations.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BudgetPopulation {
    /// The factor c, > 0 (members per evaluation^exponent, per gene when `per_gene`).
    pub coefficient: f64,
    /// The power e of the budget, in [0, 1]; 1/3.
    #[serde(default = "third")]
    pub exponent: f64,
    /// Whether NP_0 is also proportional to the number of genes; `false`.
    #[serde(default)]
    pub per_gene: bool,
}

impl BudgetPopulation {
    /// NP_0 for a genome of `dim` genes and a budget of `budget` evaluations.
    pub fn population(&self, dim: usize, budget: u64) -> usize {
        let n = if self.per_gene { dim as f64 } else { 1.0 };
        let np = self.coefficient * n * (budget as f64).powf(self.exponent);
        (np.round().min(u32::MAX as f64) as usize).max(4)
    }

    fn validate(&self) -> Result<(), GaError> {
        within(
            "shade.population_budget.coefficient",
            self.coefficient,
            "(0, 1e6]",
        )?;
        within("shade.population_budget.exponent", self.exponent, "[0, 1]")?;
        Ok(())
    }
}

/// jSO's changes to SHADE (Brest, Maučec and Bošković, "Single objective real-parameter
/// optimization: algorithm jSO", CEC 2017), [`ShadeSettings::jso`]. Every rule is on unless
/// set `false`; t = evaluations before the generation / budget (a fraction, the budget as
/// for the reduction).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct JsoSettings {
    /// current-to-pbest-w/1: v = x + F_w (x_pbest - x) + F (x_r1 - x_r2), with F_w = 0.7 F
    /// for t < 0.2, 0.8 F for t < 0.4, 1.2 F after; `true`.
    #[serde(default = "yes")]
    pub weighted_mutation: bool,
    /// The greedy fraction p falls linearly from `p_max` (t = 0) to `p_max`/2 (t = 1),
    /// the same for every member, instead of uniform in [2/NP, p_max]; `true`.
    #[serde(default = "yes")]
    pub p_decrease: bool,
    /// CR = max(CR, 0.7) for t < 0.25 and max(CR, 0.6) for t < 0.5; `true`.
    #[serde(default = "yes")]
    pub cr_floors: bool,
    /// F = min(F, 0.7) for t < 0.6; `true`.
    #[serde(default = "yes")]
    pub f_cap: bool,
    /// The last memory slot holds M_F = M_CR = 0.9 for the whole run and is never updated
    /// (needs `memory_size` >= 2); `true`.
    #[serde(default = "yes")]
    pub fixed_slot: bool,
    /// A memory update is the mean of the slot's old value and the generation's weighted
    /// mean: M[k] = (M[k] + mean)/2; `true`.
    #[serde(default = "yes")]
    pub memory_averaging: bool,
}

impl Default for JsoSettings {
    fn default() -> Self {
        JsoSettings {
            weighted_mutation: true,
            p_decrease: true,
            cr_floors: true,
            f_cap: true,
            fixed_slot: true,
            memory_averaging: true,
        }
    }
}

impl JsoSettings {
    /// A short description of the rules that are on (for `describe()`).
    fn describe(&self) -> String {
        let rules = [
            (self.weighted_mutation, "w"),
            (self.p_decrease, "p"),
            (self.cr_floors, "cr"),
            (self.f_cap, "fcap"),
            (self.fixed_slot, "slot"),
            (self.memory_averaging, "avg"),
        ];
        let on: Vec<&str> = rules.iter().filter(|r| r.0).map(|r| r.1).collect();
        format!("jso({})", on.join("+"))
    }
}

/// SHADE's final local phase ([`ShadeSettings::polish`]): CMA-ES ([`CmaesStep`], its
/// defaults otherwise, IPOP restarts included) started at the best genome found, with a
/// small step size, once a fraction of the budget is spent.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PolishSettings {
    /// The fraction of the budget after which the polish starts, in (0, 1); 0.7.
    #[serde(default = "point_seven")]
    pub at: f64,
    /// CMA-ES's population lambda, in 4..=1000; 20.
    #[serde(default = "twenty")]
    pub population: usize,
    /// CMA-ES's initial step size, a fraction of every bound's width, in (0, 1]; 0.1.
    #[serde(default = "point_one")]
    pub sigma0: f64,
}

impl Default for PolishSettings {
    fn default() -> Self {
        PolishSettings {
            at: 0.7,
            population: 20,
            sigma0: 0.1,
        }
    }
}

impl PolishSettings {
    /// The CMA-ES settings of the polish.
    pub fn cmaes(&self) -> CmaesSettings {
        CmaesSettings {
            population: Some(self.population),
            sigma0: self.sigma0,
            ..CmaesSettings::default()
        }
    }

    fn validate(&self) -> Result<(), GaError> {
        within("shade.polish.at", self.at, "(0, 1)")?;
        count_within("shade.polish.population", self.population, 4, 1_000)?;
        within("shade.polish.sigma0", self.sigma0, "(0, 1]")?;
        Ok(())
    }
}

/// How a DE population is initialised ([`ShadeSettings::initialisation`]).
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Initialisation {
    /// Every gene uniform in its bounds (as the GA's).
    #[default]
    Uniform,
    /// Latin hypercube sampling: per gene, NP equal strata of the range, one member in each
    /// (uniform within it), the strata of different genes paired by random permutations.
    LatinHypercube,
}

impl Initialisation {
    /// Whether this is the default, uniform sampling (left out when serialising).
    pub fn is_uniform(&self) -> bool {
        *self == Initialisation::Uniform
    }
}

impl Default for ShadeSettings {
    fn default() -> Self {
        ShadeSettings {
            population: None,
            population_per_gene: None,
            population_budget: None,
            p_max: 0.2,
            archive_rate: 1.0,
            memory_size: 6,
            initial_f: 0.5,
            initial_cr: 0.5,
            min_population: None,
            schedule_evaluations: None,
            polish: None,
            initialisation: Initialisation::Uniform,
            jso: None,
        }
    }
}

fn third() -> f64 {
    1.0 / 3.0
}
fn yes() -> bool {
    true
}
fn half() -> f64 {
    0.5
}
fn point_nine() -> f64 {
    0.9
}
fn point_two() -> f64 {
    0.2
}
fn one() -> f64 {
    1.0
}
fn six() -> usize {
    6
}
fn point_seven() -> f64 {
    0.7
}
fn twenty() -> usize {
    20
}
fn point_one() -> f64 {
    0.1
}

fn check_population(field: &str, np: usize, dim: usize) -> Result<(), GaError> {
    if np < 4 {
        return Err(invalid(
            field,
            format!("differential evolution needs at least 4 members, got {np}"),
        ));
    }
    at_most(
        field,
        np as u64,
        crate::MAX_POPULATION as u64,
        "MAX_POPULATION",
    )?;
    genes_within(field, np, dim)
}

impl DeSettings {
    /// Checks the settings (the population falling back to `population`); errors name the
    /// field (`de.f`).
    pub fn validate(&self, population: usize) -> Result<(), GaError> {
        check_population("de.population", self.population.unwrap_or(population), 0)?;
        within("de.f", self.f, "(0, 2]")?;
        within("de.cr", self.cr, "[0, 1]")?;
        Ok(())
    }
}

impl ShadeSettings {
    /// The (initial) population NP for a genome of `dim` genes, the GA's being `population`
    /// (a `population_budget` rule uses `schedule_evaluations`, or else falls back to the
    /// GA's population: [`ShadeSettings::resolved_population_for`] takes the run's budget).
    pub fn resolved_population(&self, population: usize, dim: usize) -> usize {
        self.resolved_population_for(population, dim, None)
    }

    /// The (initial) population NP for a genome of `dim` genes, the GA's being `population`
    /// and the run's budget `max_evaluations` (for `population_budget`, when
    /// `schedule_evaluations` is not set).
    pub fn resolved_population_for(
        &self,
        population: usize,
        dim: usize,
        max_evaluations: Option<u64>,
    ) -> usize {
        match (
            self.population,
            &self.population_budget,
            self.population_per_gene,
        ) {
            (Some(p), _, _) => p,
            (None, Some(rule), _) => match self.schedule_evaluations.or(max_evaluations) {
                Some(b) => rule.population(dim, b),
                None => population,
            },
            (None, None, Some(r)) => ((r * dim as f64).round() as usize).max(4),
            (None, None, None) => population,
        }
    }

    /// Checks the settings (the population falling back to `population`); errors name the
    /// field (`shade.p_max`).
    pub fn validate(&self, population: usize) -> Result<(), GaError> {
        if let Some(r) = self.population_per_gene {
            within("shade.population_per_gene", r, "(0, 1000]")?;
        }
        if let Some(rule) = &self.population_budget {
            rule.validate()?;
            if self.population_per_gene.is_some() {
                return Err(invalid(
                    "shade.population_budget",
                    "and shade.population_per_gene both set the population: keep one",
                ));
            }
        }
        // The dimension and the budget are not known here, so a per-gene or budget
        // population (None) is checked by DeStep::shade and set_budget, and the rules below
        // take it as at least 4.
        let np = match (
            self.population,
            &self.population_budget,
            self.population_per_gene,
        ) {
            (None, Some(_), _) | (None, None, Some(_)) => None,
            _ => Some(self.population.unwrap_or(population)),
        };
        if let Some(np) = np {
            check_population("shade.population", np, 0)?;
        }
        within("shade.p_max", self.p_max, "(0, 1]")?;
        within("shade.archive_rate", self.archive_rate, "[0, 100]")?;
        count_within("shade.memory_size", self.memory_size, 1, 1_000)?;
        within("shade.initial_f", self.initial_f, "(0, 1]")?;
        within("shade.initial_cr", self.initial_cr, "[0, 1]")?;
        if let Some(m) = self.min_population {
            if m < 4 || np.is_some_and(|np| m > np) {
                return Err(invalid(
                    "shade.min_population",
                    format!("must be at least 4 and at most the population, got {m}"),
                ));
            }
        } else if self.schedule_evaluations.is_some() && self.polish.is_none() && self.jso.is_none()
        {
            return Err(invalid(
                "shade.schedule_evaluations",
                "is the budget of the population reduction, the polish and jSO's rules: set shade.min_population, shade.polish or shade.jso too, or remove it",
            ));
        }
        if let Some(j) = &self.jso {
            if j.fixed_slot && self.memory_size < 2 {
                return Err(invalid(
                    "shade.jso.fixed_slot",
                    format!(
                        "needs shade.memory_size at least 2 (one slot fixed, one adapted), got {}",
                        self.memory_size
                    ),
                ));
            }
        }
        if let Some(p) = &self.polish {
            p.validate()?;
        }
        if let Some(b) = self.schedule_evaluations {
            let np = np.unwrap_or(4);
            if b < np as u64 || b > crate::MAX_EVALUATIONS {
                return Err(invalid(
                    "shade.schedule_evaluations",
                    format!(
                        "must be in {np}..={} (at least the population), got {b}",
                        crate::MAX_EVALUATIONS
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// What DE keeps between generations besides the population (in [`GaState::strategy`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DeState {
    /// Parents replaced by strictly better trials (SHADE; empty for rand/1/bin).
    pub archive: Vec<Vec<f64>>,
    /// Success-history memory of F, H slots (SHADE; empty for rand/1/bin).
    pub memory_f: Vec<f64>,
    /// Success-history memory of CR, H slots (SHADE; empty for rand/1/bin).
    pub memory_cr: Vec<f64>,
    /// The memory slot the next successful generation updates.
    pub memory_index: usize,
}

/// The variant and its resolved parameters.
#[derive(Clone, Debug, PartialEq)]
enum Variant {
    Rand1 {
        f: f64,
        cr: f64,
    },
    Shade {
        p_max: f64,
        archive_rate: f64,
        archive_cap: usize,
        memory_size: usize,
        initial_f: f64,
        initial_cr: f64,
        /// L-SHADE's reduction: the smallest population and the schedule's own budget.
        reduction: Option<(usize, Option<u64>)>,
        latin_hypercube: bool,
        /// jSO's rules, if any.
        jso: Option<JsoSettings>,
    },
}

/// The DE generation step (rand/1/bin or SHADE): settings and one generation's buffers,
/// no problem and no loop. The protocol is [`Strategy`]'s.
pub struct DeStep {
    bounds: Bounds,
    variant: Variant,
    np: usize,
    seed: u64,
    seeds: Vec<Vec<f64>>,
    rng: ChaCha8Rng,
    trials: Vec<Vec<f64>>,
    f: Vec<f64>,
    cr: Vec<f64>,
    order: Vec<usize>,
    sorted: Vec<f64>,
    pending: Pending,
    /// The run's `termination.max_evaluations` ([`Strategy::set_budget`]).
    budget: Option<u64>,
    /// `shade.schedule_evaluations`.
    own_budget: Option<u64>,
    /// The final CMA-ES phase: when it starts (fraction of the budget), its settings and step.
    polish: Option<(PolishSettings, CmaesStep)>,
    /// `shade.population_budget` when NP_0 waits for the run's budget
    /// ([`Strategy::set_budget`]).
    np_rule: Option<BudgetPopulation>,
}

impl DeStep {
    /// rand/1/bin with `settings` on `bounds`; the population is `settings.population` or
    /// else `population`; `seed` seeds the run's `ChaCha8Rng`.
    pub fn rand1bin(
        bounds: Bounds,
        settings: &DeSettings,
        population: usize,
        seed: u64,
    ) -> Result<DeStep, GaError> {
        settings.validate(population)?;
        let np = settings.population.unwrap_or(population);
        check_population("de.population", np, bounds.dim())?;
        Ok(DeStep::build(
            bounds,
            Variant::Rand1 {
                f: settings.f,
                cr: settings.cr,
            },
            np,
            seed,
        ))
    }

    /// SHADE with `settings` on `bounds`; the population is `settings.population` or else
    /// `population`; `seed` seeds the run's `ChaCha8Rng`.
    pub fn shade(
        bounds: Bounds,
        settings: &ShadeSettings,
        population: usize,
        seed: u64,
    ) -> Result<DeStep, GaError> {
        settings.validate(population)?;
        let np = settings.resolved_population(population, bounds.dim());
        check_population("shade.population", np, bounds.dim())?;
        if let Some(m) = settings.min_population {
            if m > np {
                return Err(invalid(
                    "shade.min_population",
                    format!("must be at most the population ({np}), got {m}"),
                ));
            }
        }
        let polish = match &settings.polish {
            Some(p) => Some((
                p.clone(),
                CmaesStep::new(bounds.clone(), &p.cmaes(), seed).map_err(|e| match e {
                    GaError::InvalidSettings { field, message } => GaError::InvalidSettings {
                        field: field.replace("cmaes.", "shade.polish."),
                        message,
                    },
                    other => other,
                })?,
            )),
            None => None,
        };
        let mut step = DeStep::build(
            bounds,
            Variant::Shade {
                p_max: settings.p_max,
                archive_rate: settings.archive_rate,
                archive_cap: (settings.archive_rate * np as f64).round() as usize,
                memory_size: settings.memory_size,
                initial_f: settings.initial_f,
                initial_cr: settings.initial_cr,
                reduction: settings
                    .min_population
                    .map(|m| (m, settings.schedule_evaluations)),
                latin_hypercube: settings.initialisation == Initialisation::LatinHypercube,
                jso: settings.jso.clone(),
            },
            np,
            seed,
        );
        step.own_budget = settings.schedule_evaluations;
        step.polish = polish;
        if settings.population.is_none() {
            step.np_rule = settings.population_budget.clone();
        }
        Ok(step)
    }

    fn build(bounds: Bounds, variant: Variant, np: usize, seed: u64) -> DeStep {
        let dim = bounds.dim();
        DeStep {
            bounds,
            variant,
            np,
            seed,
            seeds: Vec::new(),
            rng: ChaCha8Rng::seed_from_u64(seed),
            trials: vec![vec![0.0; dim]; np],
            f: vec![0.0; np],
            cr: vec![0.0; np],
            order: (0..np).collect(),
            sorted: vec![0.0; np],
            pending: Pending::Nothing,
            budget: None,
            own_budget: None,
            polish: None,
            np_rule: None,
        }
    }

    /// The polish's CMA-ES step when `state` is in the polish phase (its strategy part is
    /// CMA-ES's).
    fn polishing(&mut self, state: &GaState) -> Option<&mut CmaesStep> {
        match (&mut self.polish, &state.strategy) {
            (Some((_, c)), Some(StrategyState::Cmaes(_))) => Some(c),
            _ => None,
        }
    }

    /// The budget the schedules refer to: `schedule_evaluations` or the run's.
    fn schedule_budget(&self) -> Option<u64> {
        self.own_budget.or(self.budget)
    }

    /// jSO's rules, if set.
    fn jso(&self) -> Option<&JsoSettings> {
        match &self.variant {
            Variant::Shade { jso, .. } => jso.as_ref(),
            Variant::Rand1 { .. } => None,
        }
    }

    /// The number of memory slots that successful generations update (all but jSO's fixed
    /// slot).
    fn adapted_slots(&self, memory_size: usize) -> usize {
        match self.jso() {
            Some(j) if j.fixed_slot => memory_size - 1,
            _ => memory_size,
        }
    }

    /// The reduction's smallest population and budget, if the population shrinks.
    fn reduction(&self) -> Option<(usize, Option<u64>)> {
        match self.variant {
            Variant::Shade { reduction, .. } => reduction,
            Variant::Rand1 { .. } => None,
        }
    }

    /// The population size after a generation that brought the run to `evaluations`
    /// (L-SHADE's linear schedule, never below the smallest size nor above `current`).
    fn reduced_size(&self, current: usize, evaluations: u64) -> usize {
        let Some((min, _)) = self.reduction() else {
            return current;
        };
        let Some(budget) = self.schedule_budget() else {
            return current;
        };
        let (n0, nmin) = (self.np as f64, min as f64);
        let frac = (evaluations as f64 / budget.max(1) as f64).min(1.0);
        let target = (n0 + (nmin - n0) * frac).round() as usize;
        target.clamp(min, current)
    }

    fn de_state<'s>(&self, state: &'s GaState) -> Result<&'s DeState, GaError> {
        match &state.strategy {
            Some(StrategyState::De(d)) => Ok(d),
            _ => Err(GaError::StateMismatch(
                "strategy: a differential evolution run needs its archive and memories".into(),
            )),
        }
    }

    /// A uniform index in 0..n that is not in `not`.
    fn pick(rng: &mut ChaCha8Rng, n: usize, not: &[usize]) -> usize {
        loop {
            let r = rng.gen_range(0..n);
            if !not.contains(&r) {
                return r;
            }
        }
    }
}

impl Strategy for DeStep {
    fn algorithm(&self) -> Algorithm {
        match self.variant {
            Variant::Rand1 { .. } => Algorithm::De,
            Variant::Shade { .. } => Algorithm::Shade,
        }
    }

    fn describe(&self) -> String {
        let v = match &self.variant {
            Variant::Rand1 { f, cr } => format!("de(rand/1/bin,f={f:?},cr={cr:?})"),
            Variant::Shade {
                p_max,
                archive_cap,
                memory_size,
                initial_f,
                initial_cr,
                reduction,
                latin_hypercube,
                ..
            } => {
                // The reduction and the initialisation appear only when set, so a SHADE
                // run's description (and digest) is what it was before they existed.
                let mut extra = String::new();
                if let Some((min, _)) = reduction {
                    let b = self
                        .own_budget
                        .map_or("termination".to_string(), |b| b.to_string());
                    extra.push_str(&format!(",reduction=linear(min={min},evaluations={b})"));
                }
                if *latin_hypercube {
                    extra.push_str(",init=latin_hypercube");
                }
                if let Some(r) = &self.np_rule {
                    extra.push_str(&format!(
                        ",np0=budget(coefficient={:?},exponent={:?},per_gene={})",
                        r.coefficient, r.exponent, r.per_gene
                    ));
                }
                if let Some(j) = self.jso() {
                    let b = self
                        .own_budget
                        .map_or("termination".to_string(), |b| b.to_string());
                    extra.push_str(&format!(",{}(evaluations={b})", j.describe()));
                }
                if let Some((p, _)) = &self.polish {
                    let b = self
                        .own_budget
                        .map_or("termination".to_string(), |b| b.to_string());
                    extra.push_str(&format!(
                        ",polish=cmaes(at={:?},population={},sigma0={:?},evaluations={b})",
                        p.at, p.population, p.sigma0
                    ));
                }
                format!(
                    "shade(current-to-pbest/1/bin,p_max={p_max:?},archive={archive_cap},memory={memory_size},initial_f={initial_f:?},initial_cr={initial_cr:?},repair=midpoint{extra})"
                )
            }
        };
        format!(
            "{v};population={};{}",
            self.np,
            crate::step::describe_run(self.seed, &self.bounds)
        )
    }

    fn bounds(&self) -> &Bounds {
        &self.bounds
    }

    fn initial_len(&self) -> usize {
        self.np
    }

    fn max_batch_len(&self) -> usize {
        match &self.polish {
            Some((_, c)) => self.np.max(c.max_batch_len()),
            None => self.np,
        }
    }

    fn batch_len(&self, state: &GaState) -> usize {
        if let (Some((_, c)), Some(StrategyState::Cmaes(_))) = (&self.polish, &state.strategy) {
            return c.batch_len(state);
        }
        if self.reduction().is_some() {
            state.population.len()
        } else {
            self.np
        }
    }

    fn set_budget(&mut self, max_evaluations: Option<u64>) -> Result<(), GaError> {
        let needs = self.reduction().is_some() || self.polish.is_some() || self.jso().is_some();
        if needs && self.own_budget.is_none() && max_evaluations.is_none() {
            return Err(invalid(
                "shade.schedule_evaluations",
                "the population reduction, the polish and jSO's rules need a budget: set termination.max_evaluations or shade.schedule_evaluations",
            ));
        }
        self.budget = max_evaluations;
        if let Some(rule) = &self.np_rule {
            // NP_0 from the budget: resize the buffers (before the first ask).
            let Some(b) = self.own_budget.or(max_evaluations) else {
                return Err(invalid(
                    "shade.population_budget",
                    "needs a budget: set termination.max_evaluations or shade.schedule_evaluations",
                ));
            };
            let dim = self.bounds.dim();
            let np = rule.population(dim, b);
            check_population("shade.population_budget", np, dim)?;
            if let Some((m, _)) = self.reduction() {
                if m > np {
                    return Err(invalid(
                        "shade.min_population",
                        format!("must be at most the population ({np}), got {m}"),
                    ));
                }
            }
            self.np = np;
            self.trials = vec![vec![0.0; dim]; np];
            self.f = vec![0.0; np];
            self.cr = vec![0.0; np];
            self.order = (0..np).collect();
            self.sorted = vec![0.0; np];
            if let Variant::Shade {
                archive_rate,
                archive_cap,
                ..
            } = &mut self.variant
            {
                *archive_cap = (*archive_rate * np as f64).round() as usize;
            }
        }
        Ok(())
    }

    fn set_seeds(&mut self, seeds: Vec<Vec<f64>>) -> Result<(), GaError> {
        crate::strategy::check_seeds(&seeds, self.np, &self.bounds)?;
        self.seeds = seeds;
        Ok(())
    }

    fn ask_initial(&mut self) -> &[Vec<f64>] {
        self.trials.resize(self.np, vec![0.0; self.bounds.dim()]);
        let latin = matches!(
            self.variant,
            Variant::Shade {
                latin_hypercube: true,
                ..
            }
        );
        crate::step::initial_population(
            &mut self.rng,
            self.seed,
            &mut self.trials,
            &self.seeds,
            |rng, genomes| {
                if latin {
                    latin_hypercube(&self.bounds, rng, genomes);
                } else {
                    crate::step::sample_uniform(&self.bounds, rng, genomes);
                }
            },
        );
        self.pending = Pending::Initial;
        &self.trials
    }

    fn tell_initial(&mut self, costs: &[f64]) -> Result<GaState, GaError> {
        self.pending.check_initial(costs.len(), self.np)?;
        let mut state =
            crate::step::initial_state(self.trials.clone(), costs, &mut self.sorted, &self.rng);
        let de = match self.variant {
            Variant::Rand1 { .. } => DeState {
                archive: Vec::new(),
                memory_f: Vec::new(),
                memory_cr: Vec::new(),
                memory_index: 0,
            },
            Variant::Shade {
                memory_size,
                initial_f,
                initial_cr,
                ..
            } => {
                let mut memory_f = vec![initial_f; memory_size];
                let mut memory_cr = vec![initial_cr; memory_size];
                // jSO: the last slot stays at 0.9, 0.9.
                if self.adapted_slots(memory_size) < memory_size {
                    memory_f[memory_size - 1] = 0.9;
                    memory_cr[memory_size - 1] = 0.9;
                }
                DeState {
                    archive: Vec::new(),
                    memory_f,
                    memory_cr,
                    memory_index: 0,
                }
            }
        };
        state.strategy = Some(StrategyState::De(de));
        self.pending = Pending::Nothing;
        Ok(state)
    }

    fn ask(&mut self, state: &GaState) -> Result<&[Vec<f64>], GaError> {
        if self.polishing(state).is_some() {
            self.pending = Pending::Nothing;
            let c = self.polishing(state).expect("polishing");
            return c.ask(state);
        }
        let (np, dim) = (self.batch_len(state), self.bounds.dim());
        if np < 4 || np > self.np {
            return Err(GaError::StateMismatch(format!(
                "a population of {np}, this run's is at most {} and at least 4",
                self.np
            )));
        }
        state.check_shape(np, dim)?;
        self.trials.resize(np, vec![0.0; dim]);
        let de = self.de_state(state)?.clone();
        // jSO's rules and the fraction t of the budget spent before this generation.
        let jso = self.jso().cloned();
        let t = match self.schedule_budget() {
            Some(b) => (state.evaluations as f64 / b.max(1) as f64).min(1.0),
            None => 0.0,
        };
        self.rng.clone_from(&state.rng);
        let rng = &mut self.rng;
        let pop = &state.population;
        if let Variant::Shade { .. } = self.variant {
            crate::step::sort_by_cost(&mut self.order, &state.costs);
        }

        for i in 0..np {
            let x = &pop[i];
            let (f, cr) = match &self.variant {
                Variant::Rand1 { f, cr } => {
                    let r1 = Self::pick(rng, np, &[i]);
                    let r2 = Self::pick(rng, np, &[i, r1]);
                    let r3 = Self::pick(rng, np, &[i, r1, r2]);
                    let v = &mut self.trials[i];
                    for j in 0..dim {
                        v[j] = pop[r1][j] + f * (pop[r2][j] - pop[r3][j]);
                    }
                    (*f, *cr)
                }
                Variant::Shade { p_max, .. } => {
                    let h = de.memory_f.len();
                    let r = rng.gen_range(0..h);
                    let z: f64 = StandardNormal.sample(rng);
                    let mut cr = (de.memory_cr[r] + 0.1 * z).clamp(0.0, 1.0);
                    if jso.as_ref().is_some_and(|j| j.cr_floors) {
                        if t < 0.25 {
                            cr = cr.max(0.7);
                        } else if t < 0.5 {
                            cr = cr.max(0.6);
                        }
                    }
                    let mut f = 0.0;
                    for _ in 0..1000 {
                        let u: f64 = rng.gen();
                        f = de.memory_f[r] + 0.1 * (std::f64::consts::PI * (u - 0.5)).tan();
                        if f > 0.0 {
                            break;
                        }
                    }
                    let mut f = if f > 0.0 { f.min(1.0) } else { 1e-3 };
                    if jso.as_ref().is_some_and(|j| j.f_cap) && t < 0.6 {
                        f = f.min(0.7);
                    }
                    let pmin = 2.0 / np as f64;
                    let p = if jso.as_ref().is_some_and(|j| j.p_decrease) {
                        p_max - 0.5 * p_max * t
                    } else {
                        pmin + (p_max - pmin).max(0.0) * rng.gen::<f64>()
                    };
                    // jSO's weighted F of the step towards x_pbest.
                    let fw = if jso.as_ref().is_some_and(|j| j.weighted_mutation) {
                        f * if t < 0.2 {
                            0.7
                        } else if t < 0.4 {
                            0.8
                        } else {
                            1.2
                        }
                    } else {
                        f
                    };
                    let top = ((p * np as f64).round() as usize).clamp(2, np);
                    let pbest = self.order[rng.gen_range(0..top)];
                    let r1 = Self::pick(rng, np, &[i]);
                    let na = de.archive.len();
                    let r2 = loop {
                        let r = rng.gen_range(0..np + na);
                        if r != i && r != r1 {
                            break r;
                        }
                    };
                    let x2 = if r2 < np {
                        &pop[r2]
                    } else {
                        &de.archive[r2 - np]
                    };
                    let v = &mut self.trials[i];
                    for j in 0..dim {
                        v[j] = x[j] + fw * (pop[pbest][j] - x[j]) + f * (pop[r1][j] - x2[j]);
                    }
                    (f, cr)
                }
            };
            self.f[i] = f;
            self.cr[i] = cr;
            let jrand = rng.gen_range(0..dim);
            let u = &mut self.trials[i];
            for j in 0..dim {
                let take = rng.gen::<f64>() < cr || j == jrand;
                if !take {
                    u[j] = x[j];
                }
                // JADE's repair: halfway between the parent and the violated bound.
                let (lo, hi) = (self.bounds.lo()[j], self.bounds.hi()[j]);
                if u[j].is_nan() || u[j] < lo {
                    u[j] = 0.5 * (lo + x[j]);
                } else if u[j] > hi {
                    u[j] = 0.5 * (hi + x[j]);
                }
                u[j] = u[j].clamp(lo, hi);
            }
        }
        self.pending = Pending::Generation(state.generation);
        Ok(&self.trials[..np])
    }

    fn tell(&mut self, state: &mut GaState, costs: &[f64]) -> Result<(), GaError> {
        if let Some(c) = self.polishing(state) {
            return c.tell(state, costs);
        }
        self.pending.check_tell(state.generation)?;
        let np = self.batch_len(state);
        crate::step::check_batch(costs.len(), np)?;
        state.check_shape(np, self.bounds.dim())?;
        let mut de = self.de_state(state)?.clone();
        let mut success: Vec<(f64, f64, f64)> = Vec::new();
        for (i, &c) in costs.iter().enumerate() {
            let c = finite_or_max(c);
            if c <= state.costs[i] {
                if c < state.costs[i] {
                    success.push((self.f[i], self.cr[i], state.costs[i] - c));
                    if let Variant::Shade { archive_cap, .. } = self.variant {
                        if archive_cap > 0 {
                            de.archive.push(state.population[i].clone());
                        }
                    }
                }
                std::mem::swap(&mut state.population[i], &mut self.trials[i]);
                state.costs[i] = c;
            }
        }
        // L-SHADE's reduction: keep the best `keep` members (ties by index), in order.
        let keep = self.reduced_size(np, state.evaluations + np as u64);
        if keep < np {
            crate::step::sort_by_cost(&mut self.order, &state.costs);
            let mut stay = vec![false; np];
            for &i in &self.order[..keep] {
                stay[i] = true;
            }
            let mut k = 0;
            state.population.retain(|_| {
                k += 1;
                stay[k - 1]
            });
            let mut k = 0;
            state.costs.retain(|_| {
                k += 1;
                stay[k - 1]
            });
        }
        if let Variant::Shade {
            archive_cap,
            archive_rate,
            reduction,
            ..
        } = self.variant
        {
            let archive_cap = if reduction.is_some() {
                (archive_rate * state.population.len() as f64).round() as usize
            } else {
                archive_cap
            };
            while de.archive.len() > archive_cap {
                let k = self.rng.gen_range(0..de.archive.len());
                de.archive.swap_remove(k);
            }
            if !success.is_empty() {
                // Weights proportional to the improvements (scaled by the largest, so sums
                // of huge improvements stay finite).
                let big = success.iter().map(|s| s.2).fold(0.0, f64::max);
                let w: Vec<f64> = success
                    .iter()
                    .map(|s| if big > 0.0 { s.2 / big } else { 1.0 })
                    .collect();
                let sw: f64 = w.iter().sum();
                let (mut f2, mut f1, mut crm) = (0.0, 0.0, 0.0);
                for (s, w) in success.iter().zip(&w) {
                    f2 += w * s.0 * s.0;
                    f1 += w * s.0;
                    crm += w * s.1;
                }
                let k = de.memory_index;
                // jSO: the new value is averaged with the old one.
                let avg = self.jso().is_some_and(|j| j.memory_averaging);
                let mix = |old: f64, new: f64| if avg { 0.5 * (old + new) } else { new };
                if f1 > 0.0 {
                    de.memory_f[k] = mix(de.memory_f[k], f2 / f1);
                }
                de.memory_cr[k] = mix(de.memory_cr[k], crm / sw);
                de.memory_index = (k + 1) % self.adapted_slots(de.memory_f.len());
            }
        }
        std::mem::swap(&mut state.rng, &mut self.rng);
        state.strategy = Some(StrategyState::De(de));
        crate::strategy::record_generation(state, np, &mut self.sorted);
        self.pending = Pending::Nothing;
        // The polish starts once its fraction of the budget is spent: CMA-ES from the best.
        if let (Some((p, c)), Some(b)) = (&self.polish, self.schedule_budget()) {
            if state.evaluations as f64 >= p.at * b as f64 {
                state.strategy = Some(StrategyState::Cmaes(c.start_at(&state.best_genome)));
            }
        }
        Ok(())
    }

    fn finished(&self, state: &GaState) -> bool {
        self.polish_finished(state)
    }

    fn check_state(&self, state: &GaState) -> Result<(), (String, String)> {
        if let (Some((_, c)), Some(StrategyState::Cmaes(_))) = (&self.polish, &state.strategy) {
            return c.check_state(state);
        }
        let reduction = self.reduction();
        let fail = |field: &str, rule: String| Err((field.to_string(), rule));
        if let Some((min, _)) = reduction {
            // L-SHADE: the population shrinks, between the smallest size and the first.
            crate::strategy::check_common(state, &self.bounds, None)?;
            let n = state.population.len();
            if !(min..=self.np).contains(&n) {
                return fail(
                    "population",
                    format!(
                        "has {n} genomes, this run's population shrinks from {} to {min}",
                        self.np
                    ),
                );
            }
        } else {
            crate::strategy::check_common(state, &self.bounds, Some(self.np))?;
        }
        let Some(StrategyState::De(de)) = &state.strategy else {
            return fail(
                "strategy",
                "must hold the differential evolution state (kind \"de\")".into(),
            );
        };
        let g = state.generation as u128;
        if reduction.is_none() && state.evaluations as u128 != (g + 1) * self.np as u128 {
            return fail(
                "evaluations",
                format!(
                    "must be {} after generation {g} (population {})",
                    (g + 1) * self.np as u128,
                    self.np
                ),
            );
        }
        match &self.variant {
            Variant::Rand1 { .. } => {
                if !(de.archive.is_empty() && de.memory_f.is_empty() && de.memory_cr.is_empty()) {
                    return fail(
                        "strategy",
                        "a rand/1/bin run keeps no archive and no memories".into(),
                    );
                }
            }
            Variant::Shade {
                archive_cap,
                archive_rate,
                memory_size,
                reduction,
                ..
            } => {
                let archive_cap = if reduction.is_some() {
                    (archive_rate * state.population.len() as f64).round() as usize
                } else {
                    *archive_cap
                };
                if de.archive.len() > archive_cap {
                    return fail(
                        "strategy.archive",
                        format!(
                            "has {} members, the archive holds at most {archive_cap}",
                            de.archive.len()
                        ),
                    );
                }
                for (k, a) in de.archive.iter().enumerate() {
                    crate::strategy::check_genes(
                        &format!("strategy.archive[{k}]"),
                        a,
                        &self.bounds,
                    )?;
                }
                if de.memory_f.len() != *memory_size || de.memory_cr.len() != *memory_size {
                    return fail(
                        "strategy.memory_f",
                        format!("memories must have {memory_size} slots"),
                    );
                }
                if let Some(k) = de
                    .memory_f
                    .iter()
                    .position(|f| !(f.is_finite() && *f > 0.0 && *f <= 1.0))
                {
                    return fail(
                        &format!("strategy.memory_f[{k}]"),
                        "must be in (0, 1]".into(),
                    );
                }
                if let Some(k) = de
                    .memory_cr
                    .iter()
                    .position(|c| !(c.is_finite() && (0.0..=1.0).contains(c)))
                {
                    return fail(
                        &format!("strategy.memory_cr[{k}]"),
                        "must be in [0, 1]".into(),
                    );
                }
                let adapted = self.adapted_slots(*memory_size);
                if adapted < *memory_size
                    && (de.memory_f[adapted] != 0.9 || de.memory_cr[adapted] != 0.9)
                {
                    return fail(
                        &format!("strategy.memory_f[{adapted}]"),
                        "is jSO's fixed slot: M_F = M_CR = 0.9".into(),
                    );
                }
                if de.memory_index >= adapted {
                    return fail("strategy.memory_index", format!("must be below {adapted}"));
                }
            }
        }
        Ok(())
    }
}

impl DeStep {
    /// Whether the polish's CMA-ES has stopped after its last allowed restart (never with
    /// its default unlimited restarts).
    fn polish_finished(&self, state: &GaState) -> bool {
        match &self.polish {
            Some((_, c)) => c.finished(state),
            None => false,
        }
    }
}

/// Latin hypercube sampling of `genomes` in `bounds` ([`Initialisation::LatinHypercube`]):
/// per gene, a Fisher-Yates permutation assigns member i the stratum perm[i] of NP equal
/// strata, and the gene is uniform within it.
fn latin_hypercube(bounds: &Bounds, rng: &mut ChaCha8Rng, genomes: &mut [Vec<f64>]) {
    let np = genomes.len();
    let mut perm: Vec<usize> = (0..np).collect();
    for j in 0..bounds.dim() {
        // Fisher-Yates: member i takes stratum perm[i] of gene j.
        for i in (1..np).rev() {
            let k = rng.gen_range(0..=i);
            perm.swap(i, k);
        }
        let (lo, hi) = (bounds.lo()[j], bounds.hi()[j]);
        for (i, g) in genomes.iter_mut().enumerate() {
            let u = (perm[i] as f64 + rng.gen::<f64>()) / np as f64;
            g[j] = (lo + u * (hi - lo)).clamp(lo, hi);
        }
    }
}
