//! Pareto tools for minimisation over several objectives: dominance, the fast
//! non-dominated sort and the crowding distance of NSGA-II (Deb, Pratap, Agarwal and
//! Meyarivan, "A fast and elitist multiobjective genetic algorithm: NSGA-II", IEEE TEC 6(2),
//! 2002), the exact hypervolume, and a knee point of a front.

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
}
