//! K-lane evaluation of K different SFC maps at once (lane l = map l), for simulating several
//! GA candidates in lockstep: the same arithmetic as [`Sfc::phi`], laid out structure of
//! arrays so that the compiler can run the lanes in SIMD registers.
//!
//! [`SfcLanes::phi_v`] is bitwise equal to `maps[l].phi(x1[l], x2[l])` in every lane (tested
//! here and through the lockstep simulator): the same operations in the same order on the
//! same precomputed data. Only the control flow differs: the consequent index
//! `slot1 * slots2 + slot2` is summed in `u64` lanes from the breakpoints' comparison masks
//! and turned into the rows' addresses in the registers; each input's cell data (`start`,
//! `k`; its `c` is 1 where `k` is 0, else 0) is, with AVX-512's predicate masks, selected by
//! xor-ing the bit deltas between consecutive cells under the masks into cell 0's bits
//! (exactly cell j's bits) and one row of four consequents is loaded per lane
//! ([`lanes::Isa::columns_at`]), or, with masks as vectors (AVX2, portable), loaded with the
//! consequents from one row of eight (`Sfc::wide`, [`lanes::Isa::columns8_at`]), where a
//! masked operation would cost two; and the
//! division by the denominator (19)/(23) is skipped only when the
//! denominator is exactly 1 in every lane (else computed in every lane and discarded where
//! it is 1). The caps `if a > b { b } else { a }` are one `at_most` (x86 `min` with the
//! cap first, which returns the same operand in every case, NaN and signed zeros included).

use crate::map::{FastAxis, Sfc, FAST};
use lanes::{Isa, Mask, Row8, RowTables, Vf64, Vu64};

/// The cell data of one input of K maps, transposed to `[entry][lane]` (see `FastAxis`:
/// breakpoints padded with NaN, which compares false for every |x|), and the input's
/// weight in the consequent index `slot1 * slots2 + slot2` per lane.
#[derive(Clone, Copy, Debug)]
struct AxisLanes<const K: usize> {
    breaks: [[f64; K]; FAST],
    /// Cell 0's `start` and `k` (`c` is 1 where `k` is 0 and 0 elsewhere: `Sfc::wide`).
    start: [f64; K],
    k: [f64; K],
    /// The bits of cell b + 1's `start`, `k` xor those of cell b's: the masks of the
    /// sorted breakpoints are nested (|x| >= b_{i+1} implies |x| >= b_i; NaN padding and
    /// NaN |x| compare false), so xor-ing the deltas of the breakpoints at or below |x|
    /// into cell 0's bits gives cell j's bits exactly, as the indexed load would.
    dstart: [[f64; K]; FAST],
    dk: [[f64; K]; FAST],
    top: [f64; K],
    /// Index increment per breakpoint at or below |x| (slot + 2: twice the weight).
    step: [u64; K],
    /// Index increment for x < 0 (slot + 1: the weight; x1's is slots2, x2's 1).
    neg: [u64; K],
}

impl<const K: usize> AxisLanes<K> {
    fn new(axes: [&FastAxis; K], weight: [u64; K]) -> Self {
        AxisLanes {
            breaks: std::array::from_fn(|b| std::array::from_fn(|l| axes[l].breaks[b])),
            start: std::array::from_fn(|l| axes[l].start[0]),
            k: std::array::from_fn(|l| axes[l].k[0]),
            dstart: std::array::from_fn(|b| std::array::from_fn(|l| delta(&axes[l].start, b))),
            dk: std::array::from_fn(|b| std::array::from_fn(|l| delta(&axes[l].k, b))),
            top: std::array::from_fn(|l| axes[l].top),
            step: weight.map(|w| 2 * w),
            neg: weight,
        }
    }
}

/// The bits of `cell[b + 1]` xor those of `cell[b]`, as an `f64`.
fn delta(cell: &[f64; FAST + 1], b: usize) -> f64 {
    f64::from_bits(cell[b + 1].to_bits() ^ cell[b].to_bits())
}

/// K validated SFC maps evaluated together; build one per lockstep chunk (it copies the
/// maps' breakpoint data, about 0.6 KB per lane, and borrows their consequent tables).
#[derive(Clone, Debug)]
pub struct SfcLanes<'a, const K: usize> {
    maps: [&'a Sfc; K],
    /// Breakpoints counted per input: 3, 4 or [`FAST`], the first that covers every lane's
    /// inputs (a shorter input's NaN padding counts nothing; 3 is the paper's trapezoidal
    /// five-set input), or 0 when some lane takes the
    /// general path (minimum inference, or more than [`FAST`] breakpoints): then every lane
    /// calls [`Sfc::phi`].
    width: usize,
    x1: AxisLanes<K>,
    x2: AxisLanes<K>,
    /// Each map's `Sfc::quads`.
    quads: RowTables<'a, K>,
    /// Each map's `Sfc::wide` (a placeholder row for a map without, which has width 0).
    wide: RowTables<'a, K, Row8>,
}

/// The wide table of a map whose cells' `c` is not implied by `k` (it takes the general
/// path, which never reads it).
static NO_WIDE: [Row8; 1] = [Row8([0.0; 8])];

impl<'a, const K: usize> SfcLanes<'a, K> {
    /// The maps of lanes 0..K.
    pub fn new(maps: [&'a Sfc; K]) -> Self {
        let n = maps
            .iter()
            .map(|m| m.x1.breaks.len().max(m.x2.breaks.len()))
            .max()
            .unwrap_or(0);
        let width = match n {
            _ if maps.iter().any(|m| m.lanes == 0 || m.wide.is_empty()) => 0,
            0..=3 => 3,
            4 => 4,
            _ => FAST,
        };
        if width != 0 {
            for m in &maps {
                // The largest index `phi_fast_v` can form for m (every real breakpoint at or
                // below |x| and x < 0 in both inputs) is inside both tables.
                let (n1, n2) = (m.x1.breaks.len(), m.x2.breaks.len());
                let last = (2 * n1 + 1) * m.slots2 + 2 * n2 + 1;
                assert!(last < m.quads.len() && m.wide.len() == m.quads.len());
            }
        }
        SfcLanes {
            maps,
            width,
            x1: AxisLanes::new(maps.map(|m| &m.x1.fast), maps.map(|m| m.slots2 as u64)),
            x2: AxisLanes::new(maps.map(|m| &m.x2.fast), [1; K]),
            quads: RowTables::new(maps.map(|m| m.quads.as_slice())),
            wide: RowTables::new(maps.map(|m| match m.wide.as_slice() {
                [] => &NO_WIDE[..],
                w => w,
            })),
        }
    }

    /// The maps of lanes 0..K.
    pub fn maps(&self) -> &[&'a Sfc; K] {
        &self.maps
    }

    /// The number of breakpoints per input the SIMD location counts (3, 4 or 8: the first
    /// that covers every lane's inputs), or 0 when [`SfcLanes::phi_v`] takes the general
    /// path lane by lane.
    pub fn width(&self) -> usize {
        self.width
    }

    /// `[maps[l].phi(x1[l], x2[l]) for l in 0..K]` in N m (x1 = q~ in deg, x2 = q~' in
    /// deg/s; docs/sfc.md §4 (19)/(23), (37)), lane by lane: the form for code without SIMD
    /// registers, and the reference [`SfcLanes::phi_v`] equals bitwise.
    #[inline(always)]
    pub fn phi(&self, x1_deg: &[f64; K], x2_deg_s: &[f64; K]) -> [f64; K] {
        let mut out = [0.0; K];
        for l in 0..K {
            out[l] = self.maps[l].phi(x1_deg[l], x2_deg_s[l]);
        }
        out
    }
}

impl<const K: usize> AxisLanes<K> {
    /// Per lane: `idx` plus this input's part of the consequent index, `weight * slot`
    /// with the slot 2j + (x < 0), and the membership `t` of the slot's outer set: the
    /// arithmetic of `FastAxis::slot::<L>` (count j of breakpoints at or below |x|, |x|
    /// clamped to `top`, `c + (|x| - start) k`, capped at 1), with the cell's `start` and
    /// `k` selected by xor-ing the masked deltas instead of an indexed load (`c` follows
    /// from `k`: [`membership_v`]), and the slot summed in integer lanes straight from the
    /// comparison masks (exact, like the scalar `usize` sum).
    #[inline(always)]
    fn slots_v<T: Isa<K>, const L: usize>(&self, v: T, x: T::V, idx: T::U) -> (T::U, T::V) {
        let ax = x.abs();
        let mut idx = idx;
        let step = v.load_u64(&self.step);
        let mut start = v.load(&self.start);
        let mut k = v.load(&self.k);
        for b in 0..L {
            let m = ax.ge(v.load(&self.breaks[b]));
            idx = idx.add_where(m, step);
            start = start.xor_where(m, v.load(&self.dstart[b]));
            k = k.xor_where(m, v.load(&self.dk[b]));
        }
        let top = v.load(&self.top);
        let t = membership_v(v, ax.at_most(top), start, k);
        let idx = idx.add_where(x.lt(v.splat(0.0)), v.load_u64(&self.neg));
        (idx, t)
    }
}

impl<const K: usize> AxisLanes<K> {
    /// Per lane: `idx` plus this input's part of the consequent index (as
    /// [`AxisLanes::slots_v`]) and |x| clamped to `top`, for [`membership_v`] once the
    /// cell's `start` and `k` are loaded with the consequents (`Sfc::wide`).
    #[inline(always)]
    fn index_v<T: Isa<K>, const L: usize>(&self, v: T, x: T::V, idx: T::U) -> (T::U, T::V) {
        let ax = x.abs();
        let mut idx = idx;
        let step = v.load_u64(&self.step);
        for b in 0..L {
            idx = idx.add_where(ax.ge(v.load(&self.breaks[b])), step);
        }
        let axc = ax.at_most(v.load(&self.top));
        let idx = idx.add_where(x.lt(v.splat(0.0)), v.load_u64(&self.neg));
        (idx, axc)
    }
}

/// The membership `t` of `FastAxis::slot` from |x| clamped to `top` (`axc`) and the cell's
/// `start` and `k`, its `c` being 1 where `k` is 0 and 0 elsewhere (`Sfc::wide`):
/// `c + (axc - start) k`, capped at 1.
#[inline(always)]
fn membership_v<T: Isa<K>, const K: usize>(v: T, axc: T::V, start: T::V, k: T::V) -> T::V {
    let c = v.ones(k.eq(v.splat(0.0)));
    c.add(axc.sub(start).mul(k)).at_most(v.splat(1.0))
}

impl<const K: usize> SfcLanes<'_, K> {
    /// [`SfcLanes::phi`] in SIMD registers ([`lanes`]: AVX2 for K = 4, AVX-512 for K = 8),
    /// bitwise equal lane by lane (x1 = q~ in deg, x2 = q~' in deg/s, N m).
    /// `#[inline(always)]`: call it from code compiled with the token's features.
    #[inline(always)]
    pub fn phi_v<T: Isa<K>>(&self, v: T, x1_deg: T::V, x2_deg_s: T::V) -> T::V {
        match self.width {
            3 => self.phi_fast_v::<T, 3>(v, x1_deg, x2_deg_s),
            4 => self.phi_fast_v::<T, 4>(v, x1_deg, x2_deg_s),
            FAST => self.phi_fast_v::<T, FAST>(v, x1_deg, x2_deg_s),
            _ => v.load(&self.phi(&x1_deg.to_array(), &x2_deg_s.to_array())),
        }
    }

    /// [`SfcLanes::phi_v`] for maps whose [`SfcLanes::width`] is 1..=`L` (`L` at most 8),
    /// without the dispatch on the width, for code compiled for such maps: the location
    /// counts `L` breakpoints, and those beyond an input's own are its NaN padding, which
    /// counts nothing, so the bits are those of [`SfcLanes::phi_v`].
    ///
    /// # Panics
    /// If the width is 0 or above `L`, or `L` above 8.
    #[inline(always)]
    pub fn phi_narrow_v<T: Isa<K>, const L: usize>(
        &self,
        v: T,
        x1_deg: T::V,
        x2_deg_s: T::V,
    ) -> T::V {
        assert!(
            self.width != 0 && self.width <= L && L <= FAST,
            "width {} outside 1..={L}",
            self.width
        );
        self.phi_fast_v::<T, L>(v, x1_deg, x2_deg_s)
    }

    #[inline(always)]
    fn phi_fast_v<T: Isa<K>, const L: usize>(&self, v: T, x1: T::V, x2: T::V) -> T::V {
        // slot1 * slots2 + slot2, x1's part first: in a closed loop x2 = q~' is the input
        // that depends on the latest stage slope (see `Sfc::quads`).
        // SAFETY (both lookups): the index is in bounds by construction. Lane l's input i
        // adds its step (2 weight) for each of its first L breakpoints at or below |x|, and
        // its weight for x < 0; those past its n_i real ones are NaN padding (`FastAxis`,
        // n_i <= FAST when the width is not 0), which never compares true, so
        // idx <= (2 n1 + 1) slots2 + 2 n2 + 1 (weights slots2 and 1), below the length of
        // `quads` and `wide` (asserted in `SfcLanes::new`).
        let (t1, t2, [yaa, yba, yab, ybb]) = if T::PREDICATE_MASKS {
            // A masked operation costs what the operation alone does: select the cells'
            // data under the masks, beside the index arithmetic.
            let (idx, t1) = self.x1.slots_v::<T, L>(v, x1, v.load_u64(&[0; K]));
            let (idx, t2) = self.x2.slots_v::<T, L>(v, x2, idx);
            (t1, t2, unsafe { v.columns_at_unchecked(&self.quads, idx) })
        } else {
            // Masks are vectors: load the cells' data with the consequents instead, for
            // four more shuffles per input where the selection costs 4 L operations.
            let (idx, a1) = self.x1.index_v::<T, L>(v, x1, v.load_u64(&[0; K]));
            let (idx, a2) = self.x2.index_v::<T, L>(v, x2, idx);
            let [yaa, yba, yab, ybb, s1, k1, s2, k2] =
                unsafe { v.columns8_at_unchecked(&self.wide, idx) };
            let (t1, t2) = (membership_v(v, a1, s1, k1), membership_v(v, a2, s2, k2));
            (t1, t2, [yaa, yba, yab, ybb])
        };
        // `Sfc::combine_product`, operation for operation.
        let one = v.splat(1.0);
        let (s1, s2) = (one.sub(t1), one.sub(t2));
        let a = s1.mul(yaa).add(t1.mul(yab));
        let b = s1.mul(yba).add(t1.mul(ybb));
        let num = s2.mul(a).add(t2.mul(b));
        let den = s1.add(t1).mul(s2.add(t2));
        // As `combine_product`: den is exactly 1 in every lane unless an input is NaN, so
        // the division (whose latency would sit on the loop's critical path) runs only
        // when some lane needs it; the branch depends on t1, t2 alone, known long before
        // the consequents are loaded, and is predicted right.
        let unit = den.eq(one);
        if unit.bits() == (1_u32 << K) - 1 {
            num
        } else {
            v.select(unit, num, num.div(den))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{paper_rule_table, Family, Inference, Input, SfcSpec};

    fn map(s: f64, family: Family, inference: Inference, m1: usize) -> Sfc {
        let sup = |n: usize, w: f64| (1..=n).map(|i| w * s * (i * i) as f64).collect::<Vec<_>>();
        let n1 = match family {
            Family::Trapezoidal => 2 * m1 - 1,
            Family::Triangular => m1,
        };
        let n2 = match family {
            Family::Trapezoidal => 3,
            Family::Triangular => 2,
        };
        let (m1i, m2i) = (m1 as i32, 2);
        let rules = if m1 == 2 {
            paper_rule_table()
        } else {
            (-m2i..=m2i)
                .map(|l2| (-m1i..=m1i).map(|l1| l1 + l2).collect())
                .collect()
        };
        Sfc::new(SfcSpec {
            family,
            inference,
            x1_supports: sup(n1, 2.0),
            x2_supports: sup(n2, 30.0),
            singletons: (1..=m1 + 2).map(|i| s * (10.0 * i as f64 + 3.0)).collect(),
            rules,
        })
        .unwrap()
    }

    fn check<const K: usize>(maps: [&Sfc; K]) {
        let lanes = SfcLanes::new(maps);
        let mut next = crate::test_rng::uniform_pm1(11);
        let mut pts: Vec<([f64; K], [f64; K])> = (0..2000)
            .map(|_| {
                (
                    std::array::from_fn(|_| next() * 120.0),
                    std::array::from_fn(|_| next() * 2500.0),
                )
            })
            .collect();
        // Breakpoints themselves, the origin, infinities and NaN in single lanes.
        for m in maps {
            for (&b1, &b2) in m
                .breakpoints(Input::X1)
                .iter()
                .zip(m.breakpoints(Input::X2).iter().cycle())
            {
                pts.push(([b1; K], [-b2; K]));
                pts.push(([-b1; K], [b2; K]));
            }
        }
        pts.push(([0.0; K], [0.0; K]));
        pts.push(([-0.0; K], [-0.0; K]));
        pts.push((
            std::array::from_fn(|l| if l % 2 == 0 { -0.0 } else { 0.0 }),
            std::array::from_fn(|l| if l % 3 == 0 { 0.0 } else { -0.0 }),
        ));
        pts.push(([f64::INFINITY; K], [f64::NEG_INFINITY; K]));
        pts.push((
            std::array::from_fn(|l| if l == 0 { f64::NAN } else { 1.0 }),
            [2.0; K],
        ));
        pts.push((
            [3.0; K],
            std::array::from_fn(|l| if l + 1 == K { f64::NAN } else { -7.0 }),
        ));
        for (x1, x2) in pts {
            let got = lanes.phi(&x1, &x2);
            // The portable lanes (the wide rows' path, `Isa::PREDICATE_MASKS` false).
            let v = lanes::Portable::<K>;
            let (a, b) = (v.load(&x1), v.load(&x2));
            let mut forms = vec![lanes.phi_v(v, a, b).to_array()];
            // Without the dispatch, at the width and wider (NaN padding counts nothing).
            let w = lanes.width();
            if (1..=3).contains(&w) {
                forms.push(lanes.phi_narrow_v::<_, 3>(v, a, b).to_array());
            }
            if (1..=4).contains(&w) {
                forms.push(lanes.phi_narrow_v::<_, 4>(v, a, b).to_array());
            }
            if w != 0 {
                forms.push(lanes.phi_narrow_v::<_, FAST>(v, a, b).to_array());
            }
            for portable in forms {
                for (l, p) in portable.iter().enumerate() {
                    assert!(
                        p.to_bits() == got[l].to_bits() || (p.is_nan() && got[l].is_nan()),
                        "portable lane {l}: {p} vs {}",
                        got[l]
                    );
                }
            }
            #[cfg(target_arch = "x86_64")]
            for simd in [
                simd_phi::<K, 4>(maps, &x1, &x2),
                simd_phi::<K, 8>(maps, &x1, &x2),
            ] {
                for (l, v) in simd.iter().flatten().enumerate() {
                    assert!(
                        v.to_bits() == got[l].to_bits() || (v.is_nan() && got[l].is_nan()),
                        "SIMD lane {l}: {v} vs {}",
                        got[l]
                    );
                }
            }
            for l in 0..K {
                let want = maps[l].phi(x1[l], x2[l]);
                assert!(
                    got[l].to_bits() == want.to_bits() || (got[l].is_nan() && want.is_nan()),
                    "lane {l}: phi({}, {}) = {} (lanes) vs {want}",
                    x1[l],
                    x2[l],
                    got[l]
                );
            }
        }
    }

    /// [`SfcLanes::phi_v`] of `maps` with the `W`-lane instruction set (AVX2 for 4, AVX-512
    /// for 8), if `W == K` and the processor has it.
    #[cfg(target_arch = "x86_64")]
    fn simd_phi<const K: usize, const W: usize>(
        maps: [&Sfc; K],
        x1: &[f64; K],
        x2: &[f64; K],
    ) -> Option<[f64; K]> {
        fn run<const W: usize, T: Isa<W>>(
            t: T,
            m: [&Sfc; W],
            a: &[f64; W],
            b: &[f64; W],
        ) -> [f64; W] {
            let lanes = SfcLanes::new(m);
            let (x, y) = (t.load(a), t.load(b));
            let out = lanes.phi_v(t, x, y).to_array();
            let w = lanes.width();
            let mut narrow = Vec::new();
            if (1..=3).contains(&w) {
                narrow.push(lanes.phi_narrow_v::<_, 3>(t, x, y).to_array());
            }
            if w != 0 {
                narrow.push(lanes.phi_narrow_v::<_, FAST>(t, x, y).to_array());
            }
            for n in narrow {
                for (p, q) in n.iter().zip(&out) {
                    assert!(p.to_bits() == q.to_bits() || (p.is_nan() && q.is_nan()));
                }
            }
            out
        }
        fn cast<U: Copy, const A: usize, const B: usize>(x: &[U; A]) -> [U; B] {
            std::array::from_fn(|l| x[l])
        }
        if K != W {
            return None;
        }
        let out: [f64; W] = match W {
            4 => cast(&run::<4, _>(
                lanes::Avx2::new()?,
                cast(&maps),
                &cast(x1),
                &cast(x2),
            )),
            8 => cast(&run::<8, _>(
                lanes::Avx512::new()?,
                cast(&maps),
                &cast(x1),
                &cast(x2),
            )),
            _ => return None,
        };
        Some(cast(&out))
    }

    #[test]
    fn lanes_are_bitwise_equal_to_scalar_phi() {
        let t = Family::Trapezoidal;
        let p = Inference::Product;
        let a = map(1.0, t, p, 2);
        let b = map(0.7, t, p, 2);
        let c = map(1.3, t, p, 2);
        let d = map(2.1, t, p, 2);
        assert_eq!(SfcLanes::new([&a, &b, &c, &d]).width, 3);
        check([&a, &b, &c, &d]);
        check([&a, &b]);
        check([&d]);
        // Width 8 (m1 = 3: five breakpoints) next to width-4 lanes.
        let w = map(1.1, t, p, 3);
        let lanes = SfcLanes::new([&a, &w, &b, &c]);
        assert_eq!(lanes.width, FAST);
        check([&a, &w, &b, &c]);
        // Triangular inputs (two and four breakpoints: widths 3 and 4).
        let tri = map(0.9, Family::Triangular, p, 2);
        check([&tri, &a, &tri, &b]);
        let tri4 = map(0.8, Family::Triangular, p, 4);
        assert_eq!(SfcLanes::new([&tri4, &a, &tri, &b]).width, 4);
        check([&tri4, &a, &tri, &b]);
        // Minimum inference: the general path for the whole chunk.
        let min = map(1.0, t, Inference::Minimum, 2);
        assert_eq!(SfcLanes::new([&a, &min]).width, 0);
        check([&a, &min, &b, &c]);
        // More than FAST breakpoints (m1 = 5: nine).
        let big = map(0.5, t, p, 5);
        assert_eq!(SfcLanes::new([&big, &a]).width, 0);
        check([&big, &a, &b, &big]);
        assert_eq!(SfcLanes::new([&a, &b]).maps()[1], &b);
        // Eight lanes (AVX-512 where present).
        check([&a, &b, &c, &d, &d, &c, &b, &a]);
        check([&a, &w, &b, &c, &tri4, &a, &tri, &b]);
        check([&a, &min, &b, &c, &a, &b, &c, &d]);
    }
}
