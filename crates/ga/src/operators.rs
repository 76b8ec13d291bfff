//! GA operators behind small traits (selection, crossover, mutation), each taking the RNG
//! explicitly, plus their serialisable configurations.
//!
//! Every operator draws from the one `ChaCha8Rng` the executor owns, on the main thread, in a
//! fixed order; that is what makes a seeded run byte-identical whatever the thread count.
//! To add an operator, implement the trait and hand a boxed instance to
//! [`crate::Executor::with_selection`] (or `with_crossover` / `with_mutation`); its
//! [`Selection::name`] enters the checkpoint digest, so make it describe every parameter.

use crate::check::{at_most, invalid};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::bounds::Bounds;
use crate::GaError;

/// Picks one parent index from the costs of the current population (lower cost is better).
pub trait Selection: Send + Sync {
    /// A stable description, including parameters (enters digests and provenance).
    fn name(&self) -> String;
    /// Index of the selected individual in `costs`.
    fn select(&self, costs: &[f64], rng: &mut ChaCha8Rng) -> usize;
}

/// Produces two children from two parents.
pub trait Crossover: Send + Sync {
    /// A stable description, including parameters.
    fn name(&self) -> String;
    /// Writes the children into `c1`, `c2` (same length as the parents). Children may leave
    /// the bounds; the executor repairs them afterwards.
    fn crossover(
        &self,
        p1: &[f64],
        p2: &[f64],
        bounds: &Bounds,
        rng: &mut ChaCha8Rng,
        c1: &mut [f64],
        c2: &mut [f64],
    );
}

/// Perturbs one genome in place.
pub trait Mutation: Send + Sync {
    /// A stable description, including parameters.
    fn name(&self) -> String;
    /// Mutates `g`; genes may leave the bounds, the executor repairs them afterwards.
    fn mutate(&self, g: &mut [f64], bounds: &Bounds, rng: &mut ChaCha8Rng);
}

/// The variation operators shared by the GA and NSGA-II: crossover with probability
/// `crossover_probability` (one draw of the RNG, else copies of the parents), then mutation
/// of each child, then the bound repair.
pub(crate) struct Variation {
    /// The crossover operator.
    pub(crate) crossover: Box<dyn Crossover>,
    /// The mutation operator.
    pub(crate) mutation: Box<dyn Mutation>,
    /// The repair of genes outside the bounds.
    pub(crate) handling: crate::BoundHandling,
    /// Probability that a selected pair is crossed.
    pub(crate) crossover_probability: f64,
}

/// Settings that configure a [`Variation`]: the GA's and NSGA-II's.
pub(crate) trait VariationSettings {
    /// The crossover and mutation configurations, the bound repair and the probability that
    /// a selected pair is crossed.
    fn variation_settings(&self) -> (&CrossoverConfig, &MutationConfig, crate::BoundHandling, f64);

    /// The configured operators; errors name the offending field.
    fn variation(&self) -> Result<Variation, GaError> {
        let (crossover, mutation, handling, crossover_probability) = self.variation_settings();
        Ok(Variation {
            crossover: crossover.build()?,
            mutation: mutation.build()?,
            handling,
            crossover_probability,
        })
    }
}

impl Variation {
    /// Fills `children` pair by pair (the second child of an odd last pair goes to
    /// `scratch`): for each pair `select` picks the parents `a` then `b` among `parents`,
    /// which are then crossed (or copied), mutated and repaired into `bounds`.
    pub(crate) fn breed_pairs(
        &self,
        bounds: &Bounds,
        parents: &[Vec<f64>],
        children: &mut [Vec<f64>],
        scratch: &mut [f64],
        rng: &mut ChaCha8Rng,
        mut select: impl FnMut(&mut ChaCha8Rng) -> usize,
    ) {
        let mut i = 0;
        while i < children.len() {
            let a = select(rng);
            let b = select(rng);
            let (head, tail) = children.split_at_mut(i + 1);
            let c1 = &mut head[i];
            let c2: &mut [f64] = match tail.first_mut() {
                Some(g) => g,
                None => &mut *scratch,
            };
            self.breed_pair(bounds, (&parents[a], &parents[b]), rng, (c1, c2));
            i += 2;
        }
    }

    /// The two children of parents `a` and `b`.
    fn breed_pair(
        &self,
        bounds: &Bounds,
        (a, b): (&[f64], &[f64]),
        rng: &mut ChaCha8Rng,
        (c1, c2): (&mut [f64], &mut [f64]),
    ) {
        if rng.gen::<f64>() < self.crossover_probability {
            self.crossover.crossover(a, b, bounds, rng, c1, c2);
        } else {
            c1.copy_from_slice(a);
            c2.copy_from_slice(b);
        }
        self.mutation.mutate(c1, bounds, rng);
        self.mutation.mutate(c2, bounds, rng);
        bounds.repair(c1, self.handling);
        bounds.repair(c2, self.handling);
    }
}

/// k-tournament with replacement: the best of `size` uniformly drawn individuals; ties go
/// to the lower index.
#[derive(Clone, Debug)]
pub struct Tournament {
    /// Tournament size k >= 1 (k = 1 is uniform random selection).
    pub size: usize,
}

impl Selection for Tournament {
    fn name(&self) -> String {
        format!("tournament(size={})", self.size)
    }

    fn select(&self, costs: &[f64], rng: &mut ChaCha8Rng) -> usize {
        let n = costs.len();
        let mut best = rng.gen_range(0..n);
        for _ in 1..self.size {
            let c = rng.gen_range(0..n);
            if costs[c] < costs[best] || (costs[c] == costs[best] && c < best) {
                best = c;
            }
        }
        best
    }
}

/// Simulated binary crossover with bounds (Deb and Agrawal 1995; the bounded form of
/// Deb's NSGA-II code): each gene is crossed with probability `gene_probability`; the spread
/// factor follows a polynomial distribution of index `eta` truncated so children stay in
/// the bounds.
#[derive(Clone, Debug)]
pub struct Sbx {
    /// Distribution index eta > 0 (large = children near their parents).
    pub eta: f64,
    /// Probability that a gene is crossed (0.5 in the original).
    pub gene_probability: f64,
}

impl Crossover for Sbx {
    fn name(&self) -> String {
        format!(
            "sbx(eta={:?},gene_probability={:?})",
            self.eta, self.gene_probability
        )
    }

    fn crossover(
        &self,
        p1: &[f64],
        p2: &[f64],
        bounds: &Bounds,
        rng: &mut ChaCha8Rng,
        c1: &mut [f64],
        c2: &mut [f64],
    ) {
        let e1 = 1.0 / (self.eta + 1.0);
        for i in 0..p1.len() {
            let (a, b) = (p1[i], p2[i]);
            // Draw both numbers unconditionally: the RNG stream then does not depend on the
            // parents' values, which keeps runs easy to reason about.
            let take = rng.gen::<f64>() < self.gene_probability;
            let u = rng.gen::<f64>();
            let swap = rng.gen::<bool>();
            if !take || (a - b).abs() <= 1e-14 {
                c1[i] = a;
                c2[i] = b;
                continue;
            }
            let (y1, y2) = if a < b { (a, b) } else { (b, a) };
            let (yl, yu) = (bounds.lo()[i], bounds.hi()[i]);
            let d = y2 - y1;
            let betaq = |beta: f64| {
                let alpha = 2.0 - beta.powf(-(self.eta + 1.0));
                if u <= 1.0 / alpha {
                    (u * alpha).powf(e1)
                } else {
                    (1.0 / (2.0 - u * alpha)).powf(e1)
                }
            };
            let b1 = betaq(1.0 + 2.0 * (y1 - yl).max(0.0) / d);
            let b2 = betaq(1.0 + 2.0 * (yu - y2).max(0.0) / d);
            let x1 = (0.5 * ((y1 + y2) - b1 * d)).clamp(yl, yu);
            let x2 = (0.5 * ((y1 + y2) + b2 * d)).clamp(yl, yu);
            if swap {
                c1[i] = x2;
                c2[i] = x1;
            } else {
                c1[i] = x1;
                c2[i] = x2;
            }
        }
    }
}

/// BLX-alpha blend crossover: each child gene uniform on the parents' interval widened by
/// `alpha` times its length on both sides.
#[derive(Clone, Debug)]
pub struct Blend {
    /// Widening alpha >= 0 (0.5 is the usual choice).
    pub alpha: f64,
}

impl Crossover for Blend {
    fn name(&self) -> String {
        format!("blend(alpha={:?})", self.alpha)
    }

    fn crossover(
        &self,
        p1: &[f64],
        p2: &[f64],
        _bounds: &Bounds,
        rng: &mut ChaCha8Rng,
        c1: &mut [f64],
        c2: &mut [f64],
    ) {
        for i in 0..p1.len() {
            let (lo, hi) = (p1[i].min(p2[i]), p1[i].max(p2[i]));
            let w = hi - lo;
            let (a, b) = (lo - self.alpha * w, hi + self.alpha * w);
            c1[i] = a + (b - a) * rng.gen::<f64>();
            c2[i] = a + (b - a) * rng.gen::<f64>();
        }
    }
}

/// Polynomial mutation with bounds (Deb and Goyal 1996, bounded form of NSGA-II): each gene
/// mutates with probability `rate` (default 1/dim) by a perturbation of polynomial
/// distribution of index `eta`, scaled to its interval.
#[derive(Clone, Debug)]
pub struct PolynomialMutation {
    /// Distribution index eta > 0.
    pub eta: f64,
    /// Per-gene probability; `None` = 1 / dim.
    pub rate: Option<f64>,
}

impl Mutation for PolynomialMutation {
    fn name(&self) -> String {
        format!("polynomial(eta={:?},rate={:?})", self.eta, self.rate)
    }

    fn mutate(&self, g: &mut [f64], bounds: &Bounds, rng: &mut ChaCha8Rng) {
        let p = 1.0 / (self.eta + 1.0);
        mutate_genes(
            g,
            self.rate,
            rng,
            |rng| rng.gen::<f64>(),
            |i, y, u| {
                let (yl, yu) = (bounds.lo()[i], bounds.hi()[i]);
                let w = yu - yl;
                let d1 = ((*y - yl) / w).clamp(0.0, 1.0);
                let d2 = ((yu - *y) / w).clamp(0.0, 1.0);
                let dq = if u < 0.5 {
                    let v = 2.0 * u + (1.0 - 2.0 * u) * (1.0 - d1).powf(self.eta + 1.0);
                    v.powf(p) - 1.0
                } else {
                    let v = 2.0 * (1.0 - u) + 2.0 * (u - 0.5) * (1.0 - d2).powf(self.eta + 1.0);
                    1.0 - v.powf(p)
                };
                *y += dq * w;
            },
        );
    }
}

/// Gaussian mutation: each gene mutates with probability `rate` (default 1/dim) by
/// N(0, (sigma * (hi - lo))^2).
#[derive(Clone, Debug)]
pub struct GaussianMutation {
    /// Standard deviation as a fraction of the gene's interval.
    pub sigma: f64,
    /// Per-gene probability; `None` = 1 / dim.
    pub rate: Option<f64>,
}

impl Mutation for GaussianMutation {
    fn name(&self) -> String {
        format!("gaussian(sigma={:?},rate={:?})", self.sigma, self.rate)
    }

    fn mutate(&self, g: &mut [f64], bounds: &Bounds, rng: &mut ChaCha8Rng) {
        mutate_genes(
            g,
            self.rate,
            rng,
            |rng| -> f64 { StandardNormal.sample(rng) },
            |i, y, z| *y += z * self.sigma * (bounds.hi()[i] - bounds.lo()[i]),
        );
    }
}

/// The per-gene loop of the mutations: gene i mutates with probability `rate` (`None`:
/// 1 / dim), one uniform draw; then `draw` takes the perturbation's random number whether
/// or not the gene mutates (so the RNG stream does not depend on the hits), and `apply`
/// changes a gene that mutates.
fn mutate_genes<T>(
    g: &mut [f64],
    rate: Option<f64>,
    rng: &mut ChaCha8Rng,
    draw: impl Fn(&mut ChaCha8Rng) -> T,
    apply: impl Fn(usize, &mut f64, T),
) {
    let rate = rate.unwrap_or(1.0 / g.len() as f64);
    for (i, y) in g.iter_mut().enumerate() {
        let hit = rng.gen::<f64>() < rate;
        let x = draw(rng);
        if hit {
            apply(i, y, x);
        }
    }
}

/// Serialisable choice of the selection operator.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum SelectionConfig {
    /// [`Tournament`].
    Tournament {
        /// Tournament size.
        size: usize,
    },
}

/// Serialisable choice of the crossover operator.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum CrossoverConfig {
    /// [`Sbx`].
    Sbx {
        /// Distribution index.
        eta: f64,
        /// Per-gene crossing probability.
        gene_probability: f64,
    },
    /// [`Blend`].
    Blend {
        /// Widening factor.
        alpha: f64,
    },
}

impl CrossoverConfig {
    /// SBX with distribution index `eta` and the original's gene probability 0.5 (the
    /// crossover of the GA's and NSGA-II's defaults).
    pub fn sbx(eta: f64) -> CrossoverConfig {
        CrossoverConfig::Sbx {
            eta,
            gene_probability: 0.5,
        }
    }
}

/// Serialisable choice of the mutation operator.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum MutationConfig {
    /// [`PolynomialMutation`].
    Polynomial {
        /// Distribution index.
        eta: f64,
        /// Per-gene probability (`null` = 1/dim).
        #[serde(default)]
        rate: Option<f64>,
    },
    /// [`GaussianMutation`].
    Gaussian {
        /// Standard deviation as a fraction of the interval.
        sigma: f64,
        /// Per-gene probability (`null` = 1/dim).
        #[serde(default)]
        rate: Option<f64>,
    },
}

impl Default for MutationConfig {
    /// Polynomial mutation with eta 20 at rate 1/dim (Deb et al.; the GA's and NSGA-II's
    /// default).
    fn default() -> Self {
        MutationConfig::Polynomial {
            eta: 20.0,
            rate: None,
        }
    }
}

fn check(ok: bool, field: &str, msg: &str) -> Result<(), GaError> {
    if ok {
        Ok(())
    } else {
        Err(invalid(field, msg))
    }
}

fn check_rate(rate: Option<f64>, field: &str) -> Result<(), GaError> {
    match rate {
        None => Ok(()),
        Some(r) => check(
            r.is_finite() && (0.0..=1.0).contains(&r),
            field,
            "must be a probability in [0, 1]",
        ),
    }
}

impl SelectionConfig {
    /// The operator; errors name the offending field.
    pub fn build(&self) -> Result<Box<dyn Selection>, GaError> {
        match *self {
            SelectionConfig::Tournament { size } => {
                check(size >= 1, "selection.size", "must be at least 1")?;
                at_most(
                    "selection.size",
                    size as u64,
                    crate::MAX_TOURNAMENT_SIZE as u64,
                    "MAX_TOURNAMENT_SIZE",
                )?;
                Ok(Box::new(Tournament { size }))
            }
        }
    }
}

impl CrossoverConfig {
    /// The operator; errors name the offending field.
    pub fn build(&self) -> Result<Box<dyn Crossover>, GaError> {
        match *self {
            CrossoverConfig::Sbx {
                eta,
                gene_probability,
            } => {
                check(eta.is_finite() && eta > 0.0, "crossover.eta", "must be > 0")?;
                check_rate(Some(gene_probability), "crossover.gene_probability")?;
                Ok(Box::new(Sbx {
                    eta,
                    gene_probability,
                }))
            }
            CrossoverConfig::Blend { alpha } => {
                check(
                    alpha.is_finite() && alpha >= 0.0,
                    "crossover.alpha",
                    "must be >= 0",
                )?;
                Ok(Box::new(Blend { alpha }))
            }
        }
    }
}

impl MutationConfig {
    /// The operator; errors name the offending field.
    pub fn build(&self) -> Result<Box<dyn Mutation>, GaError> {
        match *self {
            MutationConfig::Polynomial { eta, rate } => {
                check(eta.is_finite() && eta > 0.0, "mutation.eta", "must be > 0")?;
                check_rate(rate, "mutation.rate")?;
                Ok(Box::new(PolynomialMutation { eta, rate }))
            }
            MutationConfig::Gaussian { sigma, rate } => {
                check(
                    sigma.is_finite() && sigma > 0.0,
                    "mutation.sigma",
                    "must be > 0",
                )?;
                check_rate(rate, "mutation.rate")?;
                Ok(Box::new(GaussianMutation { sigma, rate }))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn unit(dim: usize) -> Bounds {
        Bounds::new(vec![0.0; dim], vec![1.0; dim]).unwrap()
    }

    #[test]
    fn tournament_prefers_low_cost() {
        // With k = 2 on costs 0..n the selected rank is min of two uniform draws, whose
        // mean is (n-1)/3 - O(1/n), well below the uniform mean (n-1)/2.
        let costs: Vec<f64> = (0..100).map(|i| i as f64).collect();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let t = Tournament { size: 2 };
        let n = 20_000;
        let mean: f64 = (0..n)
            .map(|_| t.select(&costs, &mut rng) as f64)
            .sum::<f64>()
            / n as f64;
        assert!((mean - 99.0 / 3.0).abs() < 1.5, "mean rank {mean}");
    }

    #[test]
    fn sbx_children_stay_in_bounds_and_preserve_mean() {
        // SBX is mean-preserving when no truncation binds: c1 + c2 = p1 + p2 for every gene
        // away from the bounds (symmetric spread factors).
        let b = Bounds::new(vec![-100.0; 3], vec![100.0; 3]).unwrap();
        let s = Sbx {
            eta: 15.0,
            gene_probability: 1.0,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let (p1, p2) = ([0.1, 0.2, 0.3], [0.5, -0.2, 0.35]);
        let (mut c1, mut c2) = ([0.0; 3], [0.0; 3]);
        for _ in 0..1000 {
            s.crossover(&p1, &p2, &b, &mut rng, &mut c1, &mut c2);
            for i in 0..3 {
                assert!(b.contains(&c1) && b.contains(&c2));
                assert!(((c1[i] + c2[i]) - (p1[i] + p2[i])).abs() < 1e-2);
            }
        }
        let tight = unit(3);
        for _ in 0..1000 {
            s.crossover(
                &[0.0, 1.0, 0.5],
                &[1.0, 0.0, 0.99],
                &tight,
                &mut rng,
                &mut c1,
                &mut c2,
            );
            assert!(tight.contains(&c1) && tight.contains(&c2));
        }
    }

    #[test]
    fn polynomial_mutation_stays_in_bounds() {
        let b = unit(4);
        let m = PolynomialMutation {
            eta: 20.0,
            rate: Some(1.0),
        };
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut moved = 0;
        for _ in 0..1000 {
            let mut g = [0.0, 1.0, 0.5, 0.999];
            m.mutate(&mut g, &b, &mut rng);
            assert!(b.contains(&g), "{g:?}");
            if g[2] != 0.5 {
                moved += 1;
            }
        }
        assert!(moved > 990);
    }

    #[test]
    fn gaussian_mutation_has_the_requested_spread() {
        let b = Bounds::new(vec![0.0], vec![10.0]).unwrap();
        let m = GaussianMutation {
            sigma: 0.1,
            rate: Some(1.0),
        };
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let n = 20_000;
        let mut s2 = 0.0;
        for _ in 0..n {
            let mut g = [5.0];
            m.mutate(&mut g, &b, &mut rng);
            s2 += (g[0] - 5.0).powi(2);
        }
        let sd = (s2 / n as f64).sqrt();
        assert!((sd - 1.0).abs() < 0.03, "sd {sd}");
    }

    #[test]
    fn configs_validate() {
        assert!(SelectionConfig::Tournament { size: 0 }.build().is_err());
        let e = CrossoverConfig::Sbx {
            eta: -1.0,
            gene_probability: 0.5,
        }
        .build()
        .err()
        .unwrap();
        assert!(e.to_string().contains("crossover.eta"), "{e}");
        assert!(MutationConfig::Gaussian {
            sigma: 0.1,
            rate: Some(2.0)
        }
        .build()
        .is_err());
        let m: MutationConfig = serde_json::from_str(r#"{"kind":"polynomial","eta":20}"#).unwrap();
        assert_eq!(
            m,
            MutationConfig::Polynomial {
                eta: 20.0,
                rate: None
            }
        );
        assert!(
            serde_json::from_str::<MutationConfig>(r#"{"kind":"polynomial","eta":20,"x":1}"#)
                .is_err()
        );
    }
}
