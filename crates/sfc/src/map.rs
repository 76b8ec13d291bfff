//! The validated SFC map: precomputed cells per input and, per pair of cells, the four
//! consequents that can fire, evaluated by the four-rule fast path of docs/sfc.md §4 ((19), (23), (37)).

use crate::error::SfcError;
use crate::spec::{check_spec, Family, Inference, Input, SfcSpec};

/// One cell [start, next breakpoint) of |x| on one input: the lower active set is `lower`
/// (0..m-1), the membership of set `lower + 1` is `c + (|x| - start) * k` (a transition has
/// c = 0, k = 1/width; a flat stretch where set `lower + 1` alone is full has c = 1, k = 0).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Cell {
    start: f64,
    c: f64,
    k: f64,
    lower: usize,
}

/// Precomputed evaluation data of one input.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Axis {
    /// m of M = 2m+1 sets.
    m: usize,
    /// Positive breakpoints b_1 < ... < b_n of |x| (the supports), deg or deg/s.
    pub(crate) breaks: Vec<f64>,
    /// n + 1 cells; cell j starts at b_j (b_0 = 0), the last one extends to infinity.
    cells: Vec<Cell>,
    /// b_n: beyond it the outermost set alone is full.
    top: f64,
    /// Set that is full (membership 1) at breakpoint b_j, j = 0..n.
    full_at: Vec<usize>,
    /// The fixed-size copy [`Sfc::phi`] uses (valid when n <= [`FAST`]).
    pub(crate) fast: FastAxis,
}

/// Most breakpoints per input handled by the fixed-size location of [`Sfc::phi`]
/// (trapezoidal m <= 4, triangular m <= 8); larger inputs take the general path.
pub(crate) const FAST: usize = 8;

/// Fixed-size evaluation data of one input, so that locating a cell needs neither a loop
/// over a `Vec` nor bounds checks: breakpoints padded with NaN (a comparison with the
/// padding is false for every |x|, +inf included), and the cells as parallel arrays.
#[derive(Clone, Copy, Debug)]
pub(crate) struct FastAxis {
    pub(crate) breaks: [f64; FAST],
    pub(crate) start: [f64; FAST + 1],
    pub(crate) c: [f64; FAST + 1],
    pub(crate) k: [f64; FAST + 1],
    pub(crate) top: f64,
}

/// Bitwise: the NaN padding must compare equal to itself (the data is derived from the
/// `Axis` fields, so equal axes have bitwise equal copies).
impl PartialEq for FastAxis {
    fn eq(&self, o: &FastAxis) -> bool {
        let bits = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
        bits(&self.breaks, &o.breaks)
            && bits(&self.start, &o.start)
            && bits(&self.c, &o.c)
            && bits(&self.k, &o.k)
            && self.top.to_bits() == o.top.to_bits()
    }
}

impl FastAxis {
    fn new(breaks: &[f64], cells: &[Cell], top: f64) -> FastAxis {
        let mut f = FastAxis {
            breaks: [f64::NAN; FAST],
            start: [0.0; FAST + 1],
            c: [1.0; FAST + 1],
            k: [0.0; FAST + 1],
            top,
        };
        if breaks.len() <= FAST {
            f.breaks[..breaks.len()].copy_from_slice(breaks);
            for (j, cell) in cells.iter().enumerate() {
                f.start[j] = cell.start;
                f.c[j] = cell.c;
                f.k[j] = cell.k;
            }
        }
        f
    }

    /// Slot 2j + (x < 0) (j = cell of |x|, counted over the first `L` breakpoints) and the
    /// membership `t` of the outer of the slot's two sets; same arithmetic as
    /// [`Axis::slot`]. Branch-free: the count is a sum of comparisons (a NaN compares
    /// false everywhere: cell 0, and t = NaN), and |x| is clamped to `top` only for `t`,
    /// beside the comparisons (+inf lands in the last cell, whose k = 0 then sees a finite
    /// |x|).
    #[inline(always)]
    fn slot<const L: usize>(&self, x: f64) -> (usize, f64) {
        let ax = x.abs();
        let mut j = 0;
        for &b in &self.breaks[..L] {
            j += usize::from(ax >= b);
        }
        let axc = if ax > self.top { self.top } else { ax };
        let t = self.c[j] + (axc - self.start[j]) * self.k[j];
        // Multiplying by the precomputed 1/width may round a hair above 1.
        let t = if t > 1.0 { 1.0 } else { t };
        (2 * j + usize::from(x < 0.0), t)
    }
}

impl Axis {
    fn new(family: Family, m: usize, supports: &[f64]) -> Axis {
        let n = supports.len();
        let mut cells = Vec::with_capacity(n + 1);
        let mut full_at = Vec::with_capacity(n + 1);
        let mut start = 0.0;
        for j in 0..=n {
            let transition_k = supports.get(j).map(|&end| 1.0 / (end - start));
            let cell = match (family, transition_k) {
                // Trapezoidal: even cells are transitions k -> k+1, odd cells the flat top
                // of set (j+1)/2; the cell beyond P_{2m-1} (j = 2m-1, odd) is set m alone.
                (Family::Trapezoidal, Some(k)) if j % 2 == 0 => Cell {
                    start,
                    c: 0.0,
                    k,
                    lower: j / 2,
                },
                (Family::Trapezoidal, _) => Cell {
                    start,
                    c: 1.0,
                    k: 0.0,
                    lower: j.div_ceil(2) - 1,
                },
                // Triangular: every cell is a transition j -> j+1, beyond P_m set m alone.
                (Family::Triangular, Some(k)) => Cell {
                    start,
                    c: 0.0,
                    k,
                    lower: j,
                },
                (Family::Triangular, None) => Cell {
                    start,
                    c: 1.0,
                    k: 0.0,
                    lower: m - 1,
                },
            };
            cells.push(cell);
            full_at.push(match family {
                Family::Trapezoidal => j.div_ceil(2),
                Family::Triangular => j,
            });
            if let Some(&end) = supports.get(j) {
                start = end;
            }
        }
        let top = supports[n - 1];
        Axis {
            m,
            breaks: supports.to_vec(),
            fast: FastAxis::new(supports, &cells, top),
            cells,
            top,
            full_at,
        }
    }

    /// Number of slots of [`Axis::slot`]: two signs per cell.
    fn slots(&self) -> usize {
        2 * self.cells.len()
    }

    /// Cell index j of |x| (|x| already clamped to `top`, not NaN).
    #[inline(always)]
    fn cell_index(&self, ax: f64) -> usize {
        // Branch-free count (shuffled inputs would defeat a branch predictor).
        let mut j = 0;
        for &b in self.breaks.iter() {
            j += usize::from(ax >= b);
        }
        j
    }

    /// Slot 2j + (x < 0) of `x` and the membership `t` of the outer of its two sets (the
    /// sets of [`Axis::slot_sets`]). `x` must not be NaN.
    #[inline(always)]
    fn slot(&self, x: f64) -> (usize, f64) {
        let ax = x.abs();
        // +-inf saturate onto the outermost set: beyond `top` nothing changes.
        let ax = if ax > self.top { self.top } else { ax };
        let j = self.cell_index(ax);
        let cell = &self.cells[j];
        let t = cell.c + (ax - cell.start) * cell.k;
        // Multiplying by the precomputed 1/width may round a hair above 1.
        let t = if t > 1.0 { 1.0 } else { t };
        (2 * j + usize::from(x < 0.0), t)
    }

    /// Table positions (inner set, outer set), columns (or rows) 0..2m, of slot `slot`:
    /// the two possibly active sets, the outer one with membership `t` of [`Axis::slot`],
    /// the inner one with 1 - t.
    fn slot_sets(&self, slot: usize) -> (usize, usize) {
        let lower = self.cells[slot / 2].lower;
        if slot % 2 == 1 {
            (self.m - lower, self.m - lower - 1)
        } else {
            (self.m + lower, self.m + lower + 1)
        }
    }
}

/// `Sfc::wide` of the axes `x1`, `x2` and their quads, or nothing when a cell's `c` is not
/// 1 for `k` = 0 and 0 otherwise (never for the cells `Axis::new` makes: a flat cell has
/// c = 1, k = 0, a transition c = 0, k = 1/width > 0).
fn wide_rows(x1: &Axis, x2: &Axis, quads: &[[f64; 4]]) -> Vec<lanes::Row8> {
    let implied = |c: &Cell| c.c.to_bits() == if c.k == 0.0 { 1.0_f64 } else { 0.0 }.to_bits();
    if !x1.cells.iter().chain(&x2.cells).all(implied) {
        return Vec::new();
    }
    let slots2 = x2.slots();
    quads
        .iter()
        .enumerate()
        .map(|(i, q)| {
            let (c1, c2) = (&x1.cells[i / slots2 / 2], &x2.cells[i % slots2 / 2]);
            lanes::Row8([q[0], q[1], q[2], q[3], c1.start, c1.k, c2.start, c2.k])
        })
        .collect()
}

/// A validated sectorial fuzzy controller (docs/sfc.md §4): every sectorial condition holds, the
/// breakpoints of both inputs and the consequent values are precomputed, so [`Sfc::phi`]
/// evaluates at most four rules without allocating.
#[derive(Clone, Debug, PartialEq)]
pub struct Sfc {
    spec: SfcSpec,
    pub(crate) x1: Axis,
    pub(crate) x2: Axis,
    /// Consequent values ybar^{l1,l2} in N m at (l2 + m2) * M1 + (l1 + m1).
    ybar: Vec<f64>,
    cols: usize,
    /// The four consequents that can fire in each pair of slots (see `Axis::slot`), at
    /// slot1 * slots2 + slot2: [inner x2 inner x1, outer x2 inner x1, inner x2 outer x1,
    /// outer x2 outer x1] (pairs along x2, so the x1 weights multiply two lanes at once),
    /// so phi needs one contiguous load after locating both inputs.
    /// The x2 slot is the minor index: in a closed loop q~' is the input that depends on
    /// the latest stage slope, so its slot is added last.
    pub(crate) quads: Vec<[f64; 4]>,
    /// [`Sfc::quads`] widened for the SIMD lanes ([`crate::SfcLanes`]): row
    /// slot1 * slots2 + slot2 is the quad followed by `start` and `k` of the cells of
    /// x1's and x2's slots, `[yaa, yba, yab, ybb, start1, k1, start2, k2]`, so that one
    /// row load locates both inputs' cells too; the cells' `c` is 1 where `k` is 0 and 0
    /// elsewhere (so it is not stored). Empty when some cell's `c` is not that.
    pub(crate) wide: Vec<lanes::Row8>,
    pub(crate) slots2: usize,
    /// Breakpoints counted by the fixed-size location of product inference: 4 or [`FAST`]
    /// lanes; 0 = the general path (an input with more than [`FAST`] breakpoints, or
    /// minimum inference), so that the fast path needs a single dispatch.
    pub(crate) lanes: usize,
    inference: Inference,
    delta: f64,
}

impl Sfc {
    /// Validates `spec` against every sectorial condition of docs/sfc.md §4 (1..6) and precomputes
    /// the evaluation data. Returns the first violation found (see [`check_spec`] for all).
    pub fn new(spec: SfcSpec) -> Result<Sfc, SfcError> {
        if let Some(e) = check_spec(&spec).into_iter().next() {
            return Err(e);
        }
        let cols = spec.rules[0].len();
        let m1 = cols / 2;
        let m2 = spec.rules.len() / 2;
        let x1 = Axis::new(spec.family, m1, &spec.x1_supports);
        let x2 = Axis::new(spec.family, m2, &spec.x2_supports);
        let ybar: Vec<f64> = spec
            .rules
            .iter()
            .flat_map(|row| row.iter().map(|&r| singleton_value(&spec.singletons, r)))
            .collect();
        let delta = ybar.iter().fold(0.0_f64, |a, y| a.max(y.abs()));
        let slots2 = x2.slots();
        let mut quads = Vec::with_capacity(x1.slots() * slots2);
        for s1 in 0..x1.slots() {
            let (a1, b1) = x1.slot_sets(s1);
            for s2 in 0..slots2 {
                let (a2, b2) = x2.slot_sets(s2);
                let y = |r: usize, c: usize| ybar[r * cols + c];
                quads.push([y(a2, a1), y(b2, a1), y(a2, b1), y(b2, b1)]);
            }
        }
        let wide = wide_rows(&x1, &x2, &quads);
        let n = x1.breaks.len().max(x2.breaks.len());
        let lanes = match (spec.inference, n) {
            (Inference::Product, 0..=4) => 4,
            (Inference::Product, 5..=FAST) => FAST,
            _ => 0,
        };
        Ok(Sfc {
            inference: spec.inference,
            spec,
            x1,
            x2,
            ybar,
            cols,
            quads,
            wide,
            slots2,
            lanes,
            delta,
        })
    }

    /// The description this map was built from.
    pub fn spec(&self) -> &SfcSpec {
        &self.spec
    }

    /// phi(x1, x2) in N m, centre-average defuzzifier with product (19)/(23) or minimum (20)
    /// inference, x1 = q~ in deg, x2 = q~' in deg/s. Only the (at most) four rules of (37)
    /// that can fire are evaluated; the denominator is computed, not assumed to be 1.
    /// NaN in either input gives NaN; +-inf saturate onto the outermost sets.
    ///
    /// Cost: each input is located branch-free (a count of breakpoints below |x| over a
    /// fixed array, one multiply by a precomputed 1/width, the sign by mirroring), then one
    /// load of the four consequents; no allocation, no division in the product case. Inputs
    /// with more than 8 breakpoints and minimum inference take an out-of-line path.
    #[inline]
    pub fn phi(&self, x1_deg: f64, x2_deg_s: f64) -> f64 {
        // One well-predicted branch: the lane count is fixed per map.
        let ((k1, t1), (k2, t2)) = match self.lanes {
            4 => (
                self.x1.fast.slot::<4>(x1_deg),
                self.x2.fast.slot::<4>(x2_deg_s),
            ),
            FAST => (
                self.x1.fast.slot::<FAST>(x1_deg),
                self.x2.fast.slot::<FAST>(x2_deg_s),
            ),
            _ => return self.phi_general(x1_deg, x2_deg_s),
        };
        self.combine_product(&self.quads[k1 * self.slots2 + k2], t1, t2)
    }

    /// [`Sfc::phi`] for inputs beyond the fixed-size location, and for minimum inference.
    #[cold]
    #[inline(never)]
    fn phi_general(&self, x1_deg: f64, x2_deg_s: f64) -> f64 {
        let (k1, t1) = self.x1.slot(x1_deg);
        let (k2, t2) = self.x2.slot(x2_deg_s);
        let q = &self.quads[k1 * self.slots2 + k2];
        match self.inference {
            Inference::Product => self.combine_product(q, t1, t2),
            Inference::Minimum => minimum_combine(q, t1, t2),
        }
    }

    /// Centre average with product inference of the four rules of quad `q` (see
    /// `Sfc::quads`) with outer memberships `t1`, `t2` (inner ones `1 - t`).
    #[inline(always)]
    fn combine_product(&self, q: &[f64; 4], t1: f64, t2: f64) -> f64 {
        let (s1, s2) = (1.0 - t1, 1.0 - t2);
        // (19)/(23) with the four product weights mu_a(x1) mu_b(x2) factored:
        // num = sum_ab mu_a mu_b ybar^{ab} = s2 (s1 yaa + t1 yab) + t2 (s1 yba + t1 ybb),
        // den = sum_ab mu_a mu_b = (s1 + t1) (s2 + t2), the same sums of products in exact
        // arithmetic. A NaN input gives t = NaN, which both propagate.
        let [yaa, yba, yab, ybb] = *q;
        let a = s1 * yaa + t1 * yab;
        let b = s1 * yba + t1 * ybb;
        let num = s2 * a + t2 * b;
        let den = (s1 + t1) * (s2 + t2);
        // With t in [0, 1], fl(fl(1 - t) + t) is exactly 1 (1 - t is exact for t >= 1/2,
        // and otherwise its rounding error is at most 2^-54, which rounds back to 1), so
        // den == 1 for complementary sets and num / 1 == num: skip the division's latency
        // then, divide otherwise (a NaN den included).
        if den == 1.0 {
            num
        } else {
            num / den
        }
    }

    /// Membership mu_l(x) of set `set` (l = -m..m) of `input` at `x` (deg or deg/s); 0 for
    /// a set index outside -m..m, NaN for NaN `x`.
    pub fn membership(&self, input: Input, set: i32, x: f64) -> f64 {
        if x.is_nan() {
            return f64::NAN;
        }
        let axis = self.axis(input);
        let (slot, t) = axis.slot(x);
        let (lo, hi) = axis.slot_sets(slot);
        let l = set as i64 + axis.m as i64;
        if l == lo as i64 {
            1.0 - t
        } else if l == hi as i64 {
            t
        } else {
            0.0
        }
    }

    /// Number of sets 2m+1 of `input`.
    pub fn sets(&self, input: Input) -> usize {
        2 * self.axis(input).m + 1
    }

    /// delta = max |ybar^{l1,l2}| over the rule table, N m: the bound of P5 (and the tight
    /// supremum of |phi|, reached at the core of the rule that has it).
    pub fn delta(&self) -> f64 {
        self.delta
    }

    /// Inference of this map.
    pub fn inference(&self) -> Inference {
        self.inference
    }

    /// m of the 2m+1 sets of `input`.
    pub fn half_sets(&self, input: Input) -> usize {
        self.axis(input).m
    }

    /// Positive breakpoints b_1 < ... < b_n of |x| on `input` (the supports; b_0 = 0 is
    /// implicit), deg or deg/s. phi is bilinear (product inference) between breakpoints.
    pub fn breakpoints(&self, input: Input) -> &[f64] {
        &self.axis(input).breaks
    }

    /// The set index l >= 0 that alone is full (membership 1) at breakpoint b_j of `input`,
    /// j = 0..=n (b_0 = 0 gives set 0); `None` for j > n.
    pub fn full_set_at(&self, input: Input, j: usize) -> Option<usize> {
        self.axis(input).full_at.get(j).copied()
    }

    /// Consequent value ybar^{l1,l2} in N m (signed set indices), `None` outside the table.
    pub fn consequent(&self, l1: i64, l2: i64) -> Option<f64> {
        let m1 = self.x1.m as i64;
        let m2 = self.x2.m as i64;
        if l1.unsigned_abs() > m1 as u64 || l2.unsigned_abs() > m2 as u64 {
            return None;
        }
        Some(self.ybar[((l2 + m2) as usize) * self.cols + (l1 + m1) as usize])
    }

    fn axis(&self, input: Input) -> &Axis {
        match input {
            Input::X1 => &self.x1,
            Input::X2 => &self.x2,
        }
    }
}

/// Minimum inference (20) over a quad `[yaa, yba, yab, ybb]` (see `Sfc::quads`) with
/// outer memberships `t1`, `t2`.
#[cold]
#[inline(never)]
fn minimum_combine(q: &[f64; 4], t1: f64, t2: f64) -> f64 {
    // `min` would drop a NaN (a NaN input lands in cell 0 with t = NaN).
    if t1.is_nan() || t2.is_nan() {
        return f64::NAN;
    }
    let (s1, s2) = (1.0 - t1, 1.0 - t2);
    let [yaa, yba, yab, ybb] = *q;
    let (waa, wab, wba, wbb) = (s1.min(s2), t1.min(s2), s1.min(t2), t1.min(t2));
    let num = waa * yaa + wab * yab + wba * yba + wbb * ybb;
    let den = waa + wab + wba + wbb;
    num / den
}

/// Signed singleton value of consequent index r: Y_r, 0, or -Y_|r| (N m).
pub(crate) fn singleton_value(singletons: &[f64], r: i32) -> f64 {
    let k = r.unsigned_abs() as usize;
    if k == 0 {
        return 0.0;
    }
    let y = singletons.get(k - 1).copied().unwrap_or(f64::NAN);
    if r < 0 {
        -y
    } else {
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trapezoidal_cells_alternate_transition_and_flat() {
        // m = 2, supports P1 < P2 < P3: cells [0,P1) Z->PS, [P1,P2) PS, [P2,P3) PS->PB, PB.
        let a = Axis::new(Family::Trapezoidal, 2, &[1.0, 2.0, 4.0]);
        let kinds: Vec<(f64, f64, usize)> = a.cells.iter().map(|c| (c.c, c.k, c.lower)).collect();
        assert_eq!(
            kinds,
            vec![(0.0, 1.0, 0), (1.0, 0.0, 0), (0.0, 0.5, 1), (1.0, 0.0, 1)]
        );
        assert_eq!(a.full_at, vec![0, 1, 1, 2]);
        // Slots: cell 2 positive -> sets (PS, PB) at table positions (3, 4); negative
        // -> (NS, NB) at (1, 0).
        assert_eq!(a.slot_sets(4), (3, 4));
        assert_eq!(a.slot_sets(5), (1, 0));
        assert_eq!(a.slot(3.0), (4, 0.5));
        assert_eq!(a.slot(-3.0), (5, 0.5));
        assert_eq!(a.slot(f64::NEG_INFINITY), (7, 1.0));
    }

    #[test]
    fn triangular_cells_are_all_transitions() {
        let a = Axis::new(Family::Triangular, 2, &[1.0, 3.0]);
        let kinds: Vec<(f64, f64, usize)> = a.cells.iter().map(|c| (c.c, c.k, c.lower)).collect();
        assert_eq!(kinds, vec![(0.0, 1.0, 0), (0.0, 0.5, 1), (1.0, 0.0, 1)]);
        assert_eq!(a.full_at, vec![0, 1, 2]);
    }

    #[test]
    fn sfc_is_send_sync_clone() {
        fn check<T: Send + Sync + Clone + 'static>() {}
        check::<Sfc>();
    }

    /// A valid SFC with `m1`, `m2` trapezoidal sets a side and r(l1, l2) = l1 + l2.
    fn wide(m1: usize, m2: usize, inference: Inference) -> Sfc {
        let sup = |n: usize, s: f64| (1..=n).map(|i| s * (i * i) as f64).collect::<Vec<_>>();
        let (m1i, m2i) = (m1 as i32, m2 as i32);
        Sfc::new(SfcSpec {
            family: Family::Trapezoidal,
            inference,
            x1_supports: sup(2 * m1 - 1, 1.5),
            x2_supports: sup(2 * m2 - 1, 7.0),
            singletons: (1..=m1 + m2)
                .map(|i| 10.0 * i as f64 + (i * i) as f64)
                .collect(),
            rules: (-m2i..=m2i)
                .map(|l2| (-m1i..=m1i).map(|l1| l1 + l2).collect())
                .collect(),
        })
        .unwrap()
    }

    /// All rules summed from the memberships (a second evaluation, through `locate`).
    fn all_rules(s: &Sfc, x1: f64, x2: f64) -> f64 {
        let (m1, m2) = (s.x1.m as i64, s.x2.m as i64);
        let (mut num, mut den) = (0.0, 0.0);
        for l2 in -m2..=m2 {
            for l1 in -m1..=m1 {
                let a = s.membership(Input::X1, l1 as i32, x1);
                let b = s.membership(Input::X2, l2 as i32, x2);
                let w = match s.inference {
                    Inference::Product => a * b,
                    Inference::Minimum => a.min(b),
                };
                num += w * s.consequent(l1, l2).unwrap();
                den += w;
            }
        }
        num / den
    }

    #[test]
    fn every_location_path_matches_the_all_rules_sum() {
        // lanes 4 (n = 3), 8 (n = 5 and 7) and the general path (n = 9 > 8), both inferences.
        for (m1, m2, lanes) in [(2, 1, 4), (3, 2, 8), (4, 1, 8), (5, 3, 0)] {
            for inference in [Inference::Product, Inference::Minimum] {
                let s = wide(m1, m2, inference);
                let fast = if inference == Inference::Product {
                    lanes
                } else {
                    0
                };
                assert_eq!(s.lanes, fast);
                let (t1, t2) = (s.x1.top, s.x2.top);
                let mut next = crate::test_rng::uniform_pm1(7);
                let mut pts: Vec<(f64, f64)> = (0..400)
                    .map(|_| (next() * 1.3 * t1, next() * 1.3 * t2))
                    .collect();
                for &b1 in &s.x1.breaks {
                    for &b2 in &s.x2.breaks {
                        pts.extend([(b1, -b2), (-b1, 0.5 * b2), (b1 * (1.0 - 1e-12), b2)]);
                    }
                }
                pts.extend([(0.0, 0.0), (f64::INFINITY, -f64::INFINITY), (-1e300, 3.0)]);
                for (x1, x2) in pts {
                    let (got, want) = (s.phi(x1, x2), all_rules(&s, x1, x2));
                    assert!(
                        (got - want).abs() <= 1e-12 * s.delta(),
                        "phi({x1}, {x2}) = {got}, all rules {want}"
                    );
                }
                assert!(s.phi(f64::NAN, 1.0).is_nan() && s.phi(1.0, f64::NAN).is_nan());
                assert_eq!(s.phi(0.0, 0.0), 0.0);
            }
        }
    }

    #[test]
    fn equality_ignores_the_nan_padding() {
        let a = wide(2, 1, Inference::Product);
        assert_eq!(a, a.clone());
        assert_ne!(a, wide(2, 2, Inference::Product));
    }
}
