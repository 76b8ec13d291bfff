//! Pareto tools for minimisation over several objectives: dominance, the fast
//! non-dominated sort and the crowding distance of NSGA-II (Deb, Pratap, Agarwal and
//! Meyarivan, "A fast and elitist multiobjective genetic algorithm: NSGA-II", IEEE TEC 6(2),
//! 2002), the exact hypervolume, a knee point of a front, and an external archive of the
//! non-dominated points met during a search.

use serde::{Deserialize, Serialize};

/// Whether `a` Pareto-dominates `b` (minimisation): no objective worse, at least one
/// better.
pub fn dominates(a: &[f64], b: &[f64]) -> bool {
    let mut better = false;
    for (x, y) in a.iter().zip(b) {
        if x > y {
            return false;
        }
        if x < y {
            better = true;
        }
    }
    better
}

/// Deb's fast non-dominated sort: the indices of `objectives` by front (front 0 is the
/// non-dominated set), each front in increasing index order. O(m N^2).
pub fn non_dominated_sort(objectives: &[Vec<f64>]) -> Vec<Vec<usize>> {
    let n = objectives.len();
    let mut dominated_by: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut count = vec![0usize; n];
    for p in 0..n {
        for q in (p + 1)..n {
            if dominates(&objectives[p], &objectives[q]) {
                dominated_by[p].push(q);
                count[q] += 1;
            } else if dominates(&objectives[q], &objectives[p]) {
                dominated_by[q].push(p);
                count[p] += 1;
            }
        }
    }
    let mut fronts = Vec::new();
    let mut current: Vec<usize> = (0..n).filter(|&i| count[i] == 0).collect();
    while !current.is_empty() {
        let mut next = Vec::new();
        for &p in &current {
            for &q in &dominated_by[p] {
                count[q] -= 1;
                if count[q] == 0 {
                    next.push(q);
                }
            }
        }
        next.sort_unstable();
        fronts.push(current);
        current = next;
    }
    fronts
}

/// Crowding distances of the members `front` of `objectives` (index-aligned with `front`):
/// per objective, sort the front by it (ties by index), give the two ends infinity and every
/// other member the gap between its neighbours normalised by the objective's range; sum.
#[allow(clippy::needless_range_loop)] // j indexes the objective inside every row
pub fn crowding_distance(objectives: &[Vec<f64>], front: &[usize]) -> Vec<f64> {
    let k = front.len();
    let mut d = vec![0.0; k];
    if k == 0 {
        return d;
    }
    let m = objectives[front[0]].len();
    let mut order: Vec<usize> = (0..k).collect();
    for j in 0..m {
        order.sort_by(|&a, &b| {
            objectives[front[a]][j]
                .total_cmp(&objectives[front[b]][j])
                .then(front[a].cmp(&front[b]))
        });
        let lo = objectives[front[order[0]]][j];
        let hi = objectives[front[order[k - 1]]][j];
        d[order[0]] = f64::INFINITY;
        d[order[k - 1]] = f64::INFINITY;
        let range = hi - lo;
        if !(range > 0.0 && range.is_finite()) {
            continue;
        }
        for w in 1..k.saturating_sub(1) {
            let gap = objectives[front[order[w + 1]]][j] - objectives[front[order[w - 1]]][j];
            d[order[w]] += gap / range;
        }
    }
    d
}

/// The exact hypervolume (minimisation) of `points` against `reference`: the Lebesgue
/// measure of the region dominated by the points and bounded by the reference point. Points
/// that do not strictly dominate the reference in every objective add nothing. Two
/// objectives: a sweep, O(N log N); more: slicing along the last objective into
/// (m-1)-dimensional hypervolumes (HSO, While et al. 2006), exact, O(N^(m-1) log N), so
/// meant for 2 and 3 objectives and small fronts beyond.
pub fn hypervolume(points: &[Vec<f64>], reference: &[f64]) -> f64 {
    let m = reference.len();
    let pts: Vec<&[f64]> = points
        .iter()
        .map(|p| p.as_slice())
        .filter(|p| p.len() == m && p.iter().zip(reference).all(|(x, r)| x < r))
        .collect();
    hv(pts, reference)
}

fn hv(mut pts: Vec<&[f64]>, r: &[f64]) -> f64 {
    let m = r.len();
    if pts.is_empty() {
        return 0.0;
    }
    match m {
        1 => pts.iter().map(|p| r[0] - p[0]).fold(0.0, f64::max),
        2 => {
            pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
            let mut area = 0.0;
            let mut y = r[1];
            for p in pts {
                if p[1] < y {
                    area += (r[0] - p[0]) * (y - p[1]);
                    y = p[1];
                }
            }
            area
        }
        _ => {
            pts.sort_by(|a, b| a[m - 1].total_cmp(&b[m - 1]));
            let mut vol = 0.0;
            for k in 0..pts.len() {
                let top = if k + 1 < pts.len() {
                    pts[k + 1][m - 1]
                } else {
                    r[m - 1]
                };
                let h = top - pts[k][m - 1];
                if h > 0.0 {
                    let slice: Vec<&[f64]> = pts[..=k].iter().map(|p| &p[..m - 1]).collect();
                    vol += h * hv(slice, &r[..m - 1]);
                }
            }
            vol
        }
    }
}

/// A knee point of a front (indices into `front`): after normalising every objective to
/// [0, 1] by the front's ideal (minimum) and nadir (maximum) values, the member farthest
/// from the hyperplane through the m extreme points (the member with the lowest value of
/// each objective, ties by index) on the side of the ideal point; for two objectives, the
/// point farthest below the line through the two ends of the front. When the extremes do not
/// span a hyperplane (repeated or degenerate), the plane sum_j f_j = 1 is used. `None` for
/// an empty front; ties go to the lower index.
pub fn knee_point(front: &[Vec<f64>]) -> Option<usize> {
    let k = front.len();
    if k == 0 {
        return None;
    }
    let m = front[0].len();
    let mut lo = vec![f64::INFINITY; m];
    let mut hi = vec![f64::NEG_INFINITY; m];
    for p in front {
        for j in 0..m {
            lo[j] = lo[j].min(p[j]);
            hi[j] = hi[j].max(p[j]);
        }
    }
    let norm = |p: &[f64]| -> Vec<f64> {
        (0..m)
            .map(|j| {
                let r = hi[j] - lo[j];
                if r > 0.0 {
                    (p[j] - lo[j]) / r
                } else {
                    0.0
                }
            })
            .collect()
    };
    let f: Vec<Vec<f64>> = front.iter().map(|p| norm(p)).collect();
    let extremes: Vec<usize> = (0..m)
        .map(|j| {
            let mut best = 0;
            for i in 1..k {
                if f[i][j] < f[best][j] {
                    best = i;
                }
            }
            best
        })
        .collect();
    // The plane a . f = 1 through the extremes: E a = 1.
    let e = nalgebra::DMatrix::from_fn(m, m, |r, c| f[extremes[r]][c]);
    let ones = nalgebra::DVector::from_element(m, 1.0);
    let a = e
        .lu()
        .solve(&ones)
        .filter(|a| a.iter().all(|v| v.is_finite()) && a.norm() > 0.0)
        .unwrap_or(ones);
    let an = a.norm();
    let mut best = 0;
    let mut best_d = f64::NEG_INFINITY;
    for (i, p) in f.iter().enumerate() {
        let d = (1.0 - p.iter().zip(a.iter()).map(|(x, w)| x * w).sum::<f64>()) / an;
        if d > best_d {
            best_d = d;
            best = i;
        }
    }
    Some(best)
}

/// An external Pareto archive: the non-dominated set of every (genome, objective row) offered
/// to it, in the order they entered (a point that equals an archived point in every
/// objective does not enter; a point that enters removes the archived points it dominates).
///
/// A multi-objective search keeps one beside its population, so that a design found early
/// and later lost from the population by crowding is not lost from the result: the archive
/// after the whole run dominates or equals the final population's first front, and its
/// hypervolume is at least that front's (docs/tuning.md §8.17).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Archive {
    /// The archived genomes.
    pub genomes: Vec<Vec<f64>>,
    /// Their objective rows (index-aligned with `genomes`; no row dominates or equals
    /// another).
    pub objectives: Vec<Vec<f64>>,
}

impl Archive {
    /// An archive of the rows of `genomes` offered in index order.
    pub fn of(genomes: &[Vec<f64>], rows: &[Vec<f64>]) -> Archive {
        let mut a = Archive::default();
        a.offer_all(genomes, rows);
        a
    }

    /// Offers one point; whether it entered.
    pub fn offer(&mut self, genome: &[f64], row: &[f64]) -> bool {
        if self
            .objectives
            .iter()
            .any(|o| o.as_slice() == row || dominates(o, row))
        {
            return false;
        }
        let mut k = 0;
        for i in 0..self.objectives.len() {
            if !dominates(row, &self.objectives[i]) {
                self.objectives.swap(k, i);
                self.genomes.swap(k, i);
                k += 1;
            }
        }
        self.objectives.truncate(k);
        self.genomes.truncate(k);
        self.objectives.push(row.to_vec());
        self.genomes.push(genome.to_vec());
        true
    }

    /// Offers the points of `genomes` and `rows` (index-aligned) in index order.
    pub fn offer_all(&mut self, genomes: &[Vec<f64>], rows: &[Vec<f64>]) {
        for (g, r) in genomes.iter().zip(rows) {
            self.offer(g, r);
        }
    }

    /// The number of archived points.
    pub fn len(&self) -> usize {
        self.objectives.len()
    }

    /// Whether the archive is empty.
    pub fn is_empty(&self) -> bool {
        self.objectives.is_empty()
    }

    /// Checks the archive's shape against a run with `m` objectives: index-aligned genomes
    /// and rows, `m` values per row, no row dominating or equal to another; the first
    /// violation as (field, rule).
    pub fn check(&self, m: usize) -> Result<(), (String, String)> {
        if self.genomes.len() != self.objectives.len() {
            return Err((
                "genomes".into(),
                format!(
                    "has {} entries, objectives has {}",
                    self.genomes.len(),
                    self.objectives.len()
                ),
            ));
        }
        for (i, r) in self.objectives.iter().enumerate() {
            if r.len() != m {
                return Err((
                    format!("objectives[{i}]"),
                    format!("must hold {m} values, one per objective"),
                ));
            }
            if let Some(j) = self.objectives[..i]
                .iter()
                .position(|o| o == r || dominates(o, r) || dominates(r, o))
            {
                return Err((
                    format!("objectives[{i}]"),
                    format!("equals, dominates or is dominated by objectives[{j}]: an archive holds only non-dominated rows"),
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sort_and_crowding_of_a_hand_case() {
        // 0 and 1 and 3 are mutually non-dominated; 2 is dominated by 0; 4 by 2.
        let o = vec![
            vec![1.0, 4.0],
            vec![2.0, 2.0],
            vec![1.5, 4.5],
            vec![4.0, 1.0],
            vec![3.0, 5.0],
        ];
        assert_eq!(
            non_dominated_sort(&o),
            vec![vec![0, 1, 3], vec![2], vec![4]]
        );
        let d = crowding_distance(&o, &[0, 1, 3]);
        // Member 1: (4 - 1)/3 + (4 - 1)/3 = 2.
        assert_eq!(d[0], f64::INFINITY);
        assert_eq!(d[2], f64::INFINITY);
        assert!((d[1] - 2.0).abs() < 1e-12, "{d:?}");
    }

    #[test]
    fn hypervolume_of_hand_cases() {
        // Two points against (3, 3): 2 x 1 + 1 x 1 = 3 (union of [1,3]x[2,3] and [2,3]x[1,3]).
        let p = vec![vec![1.0, 2.0], vec![2.0, 1.0]];
        assert!((hypervolume(&p, &[3.0, 3.0]) - 3.0).abs() < 1e-12);
        // A dominated point and one outside the reference change nothing.
        let q = vec![
            vec![1.0, 2.0],
            vec![2.0, 1.0],
            vec![2.5, 2.5],
            vec![0.0, 4.0],
        ];
        assert!((hypervolume(&q, &[3.0, 3.0]) - 3.0).abs() < 1e-12);
        // 3-D: the unit cube corner (0,0,0) against (1,1,1) is 1; two boxes overlapping.
        assert!((hypervolume(&[vec![0.0; 3]], &[1.0; 3]) - 1.0).abs() < 1e-12);
        let b = vec![vec![0.0, 0.5, 0.0], vec![0.5, 0.0, 0.0]];
        // 0.5 + 0.5 - overlap 0.25 = 0.75.
        assert!((hypervolume(&b, &[1.0; 3]) - 0.75).abs() < 1e-12);
    }

    #[test]
    fn knee_of_a_convex_front_is_its_bend() {
        // f2 = 1 - sqrt(f1) sampled: the normalised distance below f1 + f2 = 1 peaks at
        // f1 = 1/4.
        let front: Vec<Vec<f64>> = (0..=100)
            .map(|i| {
                let x = i as f64 / 100.0;
                vec![x, 1.0 - x.sqrt()]
            })
            .collect();
        assert_eq!(knee_point(&front), Some(25));
        assert_eq!(knee_point(&[]), None);
    }

    #[test]
    fn archive_is_the_brute_force_non_dominated_set_in_entry_order() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for m in [2usize, 3] {
            // Coarse values, so that ties and equal rows happen.
            let rows: Vec<Vec<f64>> = (0..400)
                .map(|_| (0..m).map(|_| f64::from(rng.gen_range(0..12u8))).collect())
                .collect();
            let genomes: Vec<Vec<f64>> = (0..rows.len()).map(|i| vec![i as f64]).collect();
            let mut a = Archive::default();
            for (g, r) in genomes.iter().zip(&rows) {
                a.offer(g, r);
                assert!(a.check(m).is_ok());
            }
            // Brute force: not dominated by any offered row, the first of equal rows.
            let expect: Vec<usize> = (0..rows.len())
                .filter(|&i| {
                    !rows.iter().any(|q| dominates(q, &rows[i]))
                        && !rows[..i].iter().any(|q| *q == rows[i])
                })
                .collect();
            let got: Vec<usize> = a.genomes.iter().map(|g| g[0] as usize).collect();
            assert_eq!(got, expect, "m = {m}");
            assert_eq!(Archive::of(&genomes, &rows), a);
            // A front of its own: non_dominated_sort puts every member in front 0.
            assert_eq!(non_dominated_sort(&a.objectives).len(), 1);
        }
        let mut bad = Archive::of(&[vec![0.0], vec![1.0]], &[vec![1.0, 2.0], vec![2.0, 1.0]]);
        assert!(bad.check(2).is_ok());
        assert!(bad.check(3).is_err());
        bad.objectives[1] = vec![1.0, 3.0];
        assert_eq!(bad.check(2).unwrap_err().0, "objectives[1]");
        bad.genomes.pop();
        assert_eq!(bad.check(2).unwrap_err().0, "genomes");
    }
}
