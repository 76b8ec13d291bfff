//! Box bounds of a real-coded genome and the repair applied to children that leave them.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::GaError;

/// Per-gene closed interval `[lo[i], hi[i]]`, with `lo[i] < hi[i]`, both finite.
#[derive(Clone, Debug, PartialEq)]
pub struct Bounds {
    lo: Vec<f64>,
    hi: Vec<f64>,
}

/// How a gene that left its interval (after crossover or mutation) is brought back.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum BoundHandling {
    /// Set it to the violated bound.
    Clamp,
    /// Mirror it at the violated bound (repeatedly, so any finite value lands inside);
    /// keeps the distribution of mutations near a bound from piling up on the bound.
    #[default]
    Reflect,
}

impl Bounds {
    /// Validated bounds; errors on different lengths, an empty genome, non-finite values or
    /// `lo >= hi`.
    pub fn new(lo: Vec<f64>, hi: Vec<f64>) -> Result<Bounds, GaError> {
        if lo.len() != hi.len() {
            return Err(GaError::InvalidBounds(format!(
                "{} lower bounds but {} upper bounds",
                lo.len(),
                hi.len()
            )));
        }
        if lo.is_empty() {
            return Err(GaError::InvalidBounds("the genome has no gene".into()));
        }
        for (i, (&l, &h)) in lo.iter().zip(&hi).enumerate() {
            if !(l.is_finite() && h.is_finite() && l < h) {
                return Err(GaError::InvalidBounds(format!(
                    "gene {i}: need finite lo < hi, got [{l}, {h}]"
                )));
            }
        }
        Ok(Bounds { lo, hi })
    }

    /// Number of genes.
    pub fn dim(&self) -> usize {
        self.lo.len()
    }

    /// Lower bounds.
    pub fn lo(&self) -> &[f64] {
        &self.lo
    }

    /// Upper bounds.
    pub fn hi(&self) -> &[f64] {
        &self.hi
    }

    /// Whether every gene of `g` lies inside its interval.
    pub fn contains(&self, g: &[f64]) -> bool {
        g.len() == self.dim()
            && g.iter()
                .zip(self.lo.iter().zip(&self.hi))
                .all(|(&x, (&l, &h))| x >= l && x <= h)
    }

    /// Writes a uniformly distributed genome into `out`.
    pub fn sample_into(&self, rng: &mut ChaCha8Rng, out: &mut [f64]) {
        for (x, (&l, &h)) in out.iter_mut().zip(self.lo.iter().zip(&self.hi)) {
            *x = l + (h - l) * rng.gen::<f64>();
        }
    }

    /// Brings every gene of `g` back inside its interval; NaN genes go to the midpoint.
    pub fn repair(&self, g: &mut [f64], mode: BoundHandling) {
        for (x, (&l, &h)) in g.iter_mut().zip(self.lo.iter().zip(&self.hi)) {
            *x = repair_one(*x, l, h, mode);
        }
    }
}

fn repair_one(x: f64, l: f64, h: f64, mode: BoundHandling) -> f64 {
    if x.is_nan() {
        return 0.5 * (l + h);
    }
    if x >= l && x <= h {
        return x;
    }
    match mode {
        BoundHandling::Clamp => x.clamp(l, h),
        BoundHandling::Reflect => {
            if !x.is_finite() {
                return x.clamp(l, h);
            }
            // Reflection is periodic with period 2 (h - l): fold into [0, 2w), then mirror.
            let w = h - l;
            let y = (x - l).rem_euclid(2.0 * w);
            let r = if y <= w { l + y } else { l + 2.0 * w - y };
            r.clamp(l, h)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_bad_bounds() {
        assert!(Bounds::new(vec![0.0], vec![0.0]).is_err());
        assert!(Bounds::new(vec![0.0], vec![1.0, 2.0]).is_err());
        assert!(Bounds::new(vec![f64::NAN], vec![1.0]).is_err());
        assert!(Bounds::new(vec![], vec![]).is_err());
    }

    #[test]
    fn reflect_mirrors_at_the_bound() {
        // 1.25 is 0.25 above hi = 1 -> 0.75; -0.5 is 0.5 below lo = 0 -> 0.5;
        // 2.25 = 1 + 1 + 0.25 -> folded twice -> 0.25.
        assert_eq!(repair_one(1.25, 0.0, 1.0, BoundHandling::Reflect), 0.75);
        assert_eq!(repair_one(-0.5, 0.0, 1.0, BoundHandling::Reflect), 0.5);
        assert_eq!(repair_one(2.25, 0.0, 1.0, BoundHandling::Reflect), 0.25);
        assert_eq!(repair_one(1.25, 0.0, 1.0, BoundHandling::Clamp), 1.0);
        assert_eq!(repair_one(f64::NAN, 0.0, 1.0, BoundHandling::Clamp), 0.5);
        assert_eq!(
            repair_one(f64::INFINITY, 0.0, 1.0, BoundHandling::Reflect),
            1.0
        );
    }
}
