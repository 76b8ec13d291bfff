//! K lanes of `f64` in one SIMD register for the lockstep simulation of GA candidates:
//! four in AVX2 ([`Avx2`], [`F64x4`]) and eight in AVX-512 ([`Avx512`], [`F64x8`]), chosen at
//! run time ([`Avx2::new`], [`Avx512::new`]), so one binary runs everywhere. Code written
//! once against the [`Isa`], [`Vf64`] and [`Mask`] traits runs on either.
//!
//! Every operation is the lane-wise IEEE-754 operation of the scalar code it replaces:
//! addition, subtraction, multiplication and division round the same at any vector width,
//! comparisons are the ordered, quiet predicates of Rust's `<`, `>`, `>=`, `==` (false when
//! either side is NaN), a select copies bits, `at_most` / `at_least` are the scalar
//! `if a > b { b } else { a }` / `if a < b { b } else { a }` (x86 `min` / `max` with the
//! bound first return exactly that operand, NaN and signed zeros included), `xor_where`
//! and the `u64` lanes ([`Vu64`], table indexes; [`Isa::columns_at`] turns them into row
//! addresses in the registers) are integer bit operations, and nothing is fused (no FMA). So a K-lane
//! computation written operation for operation like its scalar original gives the same bits
//! in every lane, and the simulator's output does not depend on the processor.
//!
//! Vectors are made through a token, which exists only once its instruction set is
//! detected, so every method is safe. The methods are `#[inline(always)]` wrappers of the
//! intrinsics; call the code that uses them (itself `#[inline(always)]`, without closures)
//! from a function marked `#[target_feature(enable = ...)]` with the token's features
//! ([`Avx2::FEATURES`], [`Avx512::FEATURES`]), which compiles it all with them (elsewhere each
//! intrinsic stays an out-of-line call). On other architectures the types do not exist and
//! [`avx2_detected`] is false.

#![warn(missing_docs)]

/// Whether this processor runs the [`Avx2`] code (x86-64 with AVX2; the result is cached
/// by the standard library).
#[inline]
pub fn avx2_detected() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Whether this processor runs the [`Avx512`] code (x86-64 with AVX-512F and AVX2).
#[inline]
pub fn avx512_detected() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::is_x86_feature_detected!("avx512f") && std::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// A proof that an instruction set with K lanes of `f64` is present: makes its vectors.
pub trait Isa<const K: usize>: Copy {
    /// The register type.
    type V: Vf64<K, M = Self::M>;
    /// Its comparison masks.
    type M: Mask;
    /// Its `u64` lanes (table indexes), with the same masks.
    type U: Vu64<K, M = Self::M>;
    /// All lanes `x`.
    fn splat(self, x: f64) -> Self::V;
    /// Lanes `a[0..K]`.
    fn load(self, a: &[f64; K]) -> Self::V;
    /// `u64` lanes `a[0..K]`.
    fn load_u64(self, a: &[u64; K]) -> Self::U;
    /// `if m { a } else { b }` lane-wise (bit copies).
    #[inline(always)]
    fn select(self, m: Self::M, a: Self::V, b: Self::V) -> Self::V {
        Self::V::select(m, a, b)
    }
    /// 1.0 where `m` holds, 0.0 elsewhere.
    fn ones(self, m: Self::M) -> Self::V;
    /// Component i of every lane's row: `out[i]` lane l is `rows[l][i]` (a K x 4
    /// transpose of four-value rows).
    fn columns(self, rows: [&[f64; 4]; K]) -> [Self::V; 4];
    /// Column c of K rows of `C` values as lanes: `out[c]` lane l is `rows[l][c]` (lane
    /// parameters gathered once, outside the loops; [`Isa::columns`] is the four-value
    /// transpose of table rows).
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // index loops: no closures under target_feature
    fn columns_of<const C: usize>(self, rows: &[[f64; C]; K]) -> [Self::V; C] {
        let mut t = [[0.0; K]; C];
        for l in 0..K {
            for c in 0..C {
                t[c][l] = rows[l][c];
            }
        }
        let mut out = [self.splat(0.0); C];
        for c in 0..C {
            out[c] = self.load(&t[c]);
        }
        out
    }
    /// [`Isa::columns`] of row `idx[l]` of table l in every lane l, the rows' addresses
    /// computed in the registers (one bounds check of all lanes, one shift and one add)
    /// instead of lane by lane.
    ///
    /// # Panics
    /// If some `idx[l]` is not below the length of table l.
    #[inline(always)]
    fn columns_at(self, tables: &RowTables<'_, K>, idx: Self::U) -> [Self::V; 4] {
        let idx = idx.to_array();
        let mut rows = [&tables.tables[0][0]; K];
        for l in 0..K {
            rows[l] = &tables.tables[l][idx[l] as usize];
        }
        self.columns(rows)
    }
    /// [`Isa::columns_at`] of tables of eight-value rows ([`Row8`]): `out[i]` lane l is
    /// `tables[l][idx[l]].0[i]` (a K x 8 transpose).
    ///
    /// # Panics
    /// If some `idx[l]` is not below the length of table l.
    #[inline(always)]
    fn columns8_at(self, tables: &RowTables<'_, K, Row8>, idx: Self::U) -> [Self::V; 8] {
        let idx = idx.to_array();
        let mut out = [[0.0; K]; 8];
        for l in 0..K {
            let row = &tables.tables[l][idx[l] as usize];
            for (o, x) in out.iter_mut().zip(row.0) {
                o[l] = x;
            }
        }
        out.map(|c| self.load(&c))
    }
    /// [`Isa::columns_at`] without the bounds check, for indexes in bounds by
    /// construction.
    ///
    /// # Safety
    /// Every `idx[l]` must be below the length of table l.
    #[inline(always)]
    unsafe fn columns_at_unchecked(self, tables: &RowTables<'_, K>, idx: Self::U) -> [Self::V; 4] {
        self.columns_at(tables, idx)
    }
    /// [`Isa::columns8_at`] without the bounds check, for indexes in bounds by
    /// construction.
    ///
    /// # Safety
    /// Every `idx[l]` must be below the length of table l.
    #[inline(always)]
    unsafe fn columns8_at_unchecked(
        self,
        tables: &RowTables<'_, K, Row8>,
        idx: Self::U,
    ) -> [Self::V; 8] {
        self.columns8_at(tables, idx)
    }
    /// Whether comparison masks are predicate registers (AVX-512), so that an operation
    /// under a mask costs one instruction, as the operation alone; otherwise (masks as
    /// vectors of all-ones and zero lanes) it costs two, an `and` and the operation.
    const PREDICATE_MASKS: bool = false;
}

/// Eight `f64` on one 64-byte cache line: a row of a wide table ([`Isa::columns8_at`]).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(64))]
pub struct Row8(pub [f64; 8]);

impl Row8 {
    /// Values 0..4.
    #[inline(always)]
    pub fn lo(&self) -> &[f64; 4] {
        self.0.first_chunk().expect("eight values")
    }

    /// Values 4..8.
    #[inline(always)]
    pub fn hi(&self) -> &[f64; 4] {
        self.0.last_chunk().expect("eight values")
    }
}

/// K tables of rows (four `f64`, or eight in a [`Row8`]), lane l reading table l
/// ([`Isa::columns_at`], [`Isa::columns8_at`]): the tables, and their addresses and lengths
/// as `u64` lanes.
#[derive(Clone, Copy, Debug)]
pub struct RowTables<'a, const K: usize, R = [f64; 4]> {
    tables: [&'a [R]; K],
    /// Address of row 0 of each table (its provenance exposed).
    addr: [u64; K],
    /// Row count of each table.
    len: [u64; K],
}

impl<'a, const K: usize, R> RowTables<'a, K, R> {
    /// The tables of lanes 0..K; each must have a row (panics otherwise).
    pub fn new(tables: [&'a [R]; K]) -> Self {
        assert!(tables.iter().all(|t| !t.is_empty()), "an empty row table");
        RowTables {
            tables,
            addr: tables.map(|t| t.as_ptr().expose_provenance() as u64),
            len: tables.map(|t| t.len() as u64),
        }
    }
}

/// The panic of [`Isa::columns_at`], out of line.
#[cold]
#[inline(never)]
#[cfg(target_arch = "x86_64")]
fn row_out_of_bounds() -> ! {
    panic!("row index out of bounds")
}

/// K lanes of `f64` (lane l = element l of the array it was loaded from).
pub trait Vf64<const K: usize>: Copy {
    /// The comparison masks.
    type M: Mask;
    /// `self + o` lane-wise.
    fn add(self, o: Self) -> Self;
    /// `self - o` lane-wise.
    fn sub(self, o: Self) -> Self;
    /// `self * o` lane-wise.
    fn mul(self, o: Self) -> Self;
    /// `self / o` lane-wise.
    fn div(self, o: Self) -> Self;
    /// `self >= o` lane-wise.
    fn ge(self, o: Self) -> Self::M;
    /// `self > o` lane-wise.
    fn gt(self, o: Self) -> Self::M;
    /// `self < o` lane-wise.
    fn lt(self, o: Self) -> Self::M;
    /// `self == o` lane-wise (-0 == +0).
    fn eq(self, o: Self) -> Self::M;
    /// `f64::sqrt` lane-wise (IEEE-754 square root, correctly rounded like the scalar one;
    /// NaN for negative lanes).
    fn sqrt(self) -> Self;
    /// `f64::abs` lane-wise (clears the sign bit).
    fn abs(self) -> Self;
    /// `f64::copysign(self, sign)` lane-wise.
    fn copysign(self, sign: Self) -> Self;
    /// `if m { a } else { b }` lane-wise.
    fn select(m: Self::M, a: Self, b: Self) -> Self;
    /// `if self > hi { hi } else { self }` lane-wise (a NaN `self` passes, -0 and +0 keep
    /// `self`): one x86 `min` with `hi` first, instead of a comparison and a select.
    fn at_most(self, hi: Self) -> Self;
    /// `if self < lo { lo } else { self }` lane-wise (a NaN `self` passes, -0 and +0 keep
    /// `self`): one x86 `max` with `lo` first.
    fn at_least(self, lo: Self) -> Self;
    /// The bits of `self` xor those of `d` where `m` holds, `self` elsewhere (a bit
    /// operation: with `d = a ^ self` it selects `a`, for two operations where AVX2's
    /// `select` costs three).
    fn xor_where(self, m: Self::M, d: Self) -> Self;
    /// The lanes as an array.
    fn to_array(self) -> [f64; K];
    /// The lanes truncated to `i32` (`x as i32` for |x| < 2^31; out of range gives
    /// `i32::MIN`), straight from the register: no round trip through memory, whose
    /// store-to-load forwarding from a wide store to narrow loads stalls.
    fn to_i32(self) -> [i32; K];
}

/// K lanes of `u64`, for table indexes summed from comparison masks in the registers (so
/// that a lookup needs no conversion from `f64` lanes, only the extraction of the indexes).
pub trait Vu64<const K: usize>: Copy {
    /// The comparison masks of the `f64` lanes.
    type M: Mask;
    /// `self + o` (wrapping) in the lanes where `m` holds, `self` elsewhere.
    fn add_where(self, m: Self::M, o: Self) -> Self;
    /// The lanes as an array, straight from the register (no round trip through memory).
    fn to_array(self) -> [u64; K];
}

/// A lane-wise comparison result.
pub trait Mask: Copy {
    /// Bit l set where lane l holds.
    fn bits(self) -> u32;
    /// Lane-wise and.
    fn and(self, o: Self) -> Self;
    /// Lane-wise or.
    fn or(self, o: Self) -> Self;
    /// Lane-wise `self and not o`.
    fn and_not(self, o: Self) -> Self;
}

/// The lane-wise arithmetic (`add`, `sub`, `mul`, `div`: `$v($op(self.0, o.0))`) and the
/// comparisons (`ge`, `gt`, `lt`, `eq`: ordered, quiet, so false when either side is NaN:
/// `$m($cmp::<_CMP_.._OQ>(self.0, o.0))`) of an x86 vector type, inside its `Vf64` impl.
/// Shared by the AVX2 and AVX-512 impls, which differ only in the intrinsics named.
#[cfg(target_arch = "x86_64")]
macro_rules! x86_lane_ops {
    ($v:ident, $m:ident, $cmp:ident, $add:ident, $sub:ident, $mul:ident, $div:ident) => {
        x86_lane_ops!(@binary $v: add $add, sub $sub, mul $mul, div $div);
        x86_lane_ops!(@compare $v, $m, $cmp: ge _CMP_GE_OQ, gt _CMP_GT_OQ, lt _CMP_LT_OQ, eq _CMP_EQ_OQ);
    };
    (@binary $v:ident: $($name:ident $intr:ident),*) => {
        $(
            #[inline(always)]
            fn $name(self, o: $v) -> $v {
                // SAFETY: the token's features are present (a vector exists only through a token).
                $v(unsafe { $intr(self.0, o.0) })
            }
        )*
    };
    (@compare $v:ident, $m:ident, $cmp:ident: $($name:ident $pred:ident),*) => {
        $(
            #[inline(always)]
            fn $name(self, o: $v) -> $m {
                // SAFETY: the token's features are present (a vector exists only through a token).
                $m(unsafe { $cmp::<$pred>(self.0, o.0) })
            }
        )*
    };
}

mod portable;
pub use portable::{LaneMask, Lanes, LanesU64, Portable};

#[cfg(target_arch = "x86_64")]
mod x86;
#[cfg(target_arch = "x86_64")]
mod x86_512;
#[cfg(target_arch = "x86_64")]
pub use x86::{Avx2, F64x4, M64x4, U64x4};
#[cfg(target_arch = "x86_64")]
pub use x86_512::{Avx512, F64x8, M64x8, U64x8};

#[cfg(test)]
mod tests {
    use super::*;

    /// Bitwise equal, any NaN matching any NaN (payloads differ between constant folding
    /// and the processor's default NaN, and nothing downstream reads them).
    fn same<const K: usize>(a: [f64; K], b: [f64; K]) {
        for (x, y) in a.iter().zip(b) {
            assert!(
                x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()),
                "{a:?} vs {b:?}"
            );
        }
    }

    /// Every operation of `t`'s vectors against the scalar operation, lane by lane.
    fn check<const K: usize, T: Isa<K>>(t: T) {
        let pool = [
            1.5,
            -0.0,
            f64::NAN,
            -3.25e-300,
            0.1,
            0.0,
            2.0,
            f64::INFINITY,
            -7.5,
        ];
        let a: [f64; K] = std::array::from_fn(|l| pool[l % pool.len()]);
        let b: [f64; K] = std::array::from_fn(|l| pool[(l + 4) % pool.len()]);
        let (x, y) = (t.load(&a), t.load(&b));
        let f = |op: fn(f64, f64) -> f64| -> [f64; K] { std::array::from_fn(|l| op(a[l], b[l])) };
        same(x.add(y).to_array(), f(|p, q| p + q));
        same(x.sub(y).to_array(), f(|p, q| p - q));
        same(x.mul(y).to_array(), f(|p, q| p * q));
        same(x.div(y).to_array(), f(|p, q| p / q));
        same(x.abs().to_array(), a.map(f64::abs));
        same(x.sqrt().to_array(), a.map(f64::sqrt));
        same(y.copysign(x).to_array(), f(|p, q| q.copysign(p)));
        let pick = |m: T::M| t.select(m, x, y).to_array();
        same(pick(x.ge(y)), f(|p, q| if p >= q { p } else { q }));
        same(pick(x.gt(y)), f(|p, q| if p > q { p } else { q }));
        same(pick(x.lt(y)), f(|p, q| if p < q { p } else { q }));
        same(pick(x.eq(y)), f(|p, q| if p == q { p } else { q }));
        let bits = |r: [f64; K]| r.map(f64::to_bits);
        let cap = f(|p, q| if p > q { q } else { p });
        let floor = f(|p, q| if p < q { q } else { p });
        assert_eq!(bits(x.at_most(y).to_array()), bits(cap));
        assert_eq!(bits(x.at_least(y).to_array()), bits(floor));
        let xw = |m: T::M| -> [u64; K] { x.xor_where(m, y).to_array().map(f64::to_bits) };
        let xb = |p: fn(f64, f64) -> bool| -> [u64; K] {
            std::array::from_fn(|l| {
                let (u, w) = (a[l].to_bits(), b[l].to_bits());
                if p(a[l], b[l]) {
                    u ^ w
                } else {
                    u
                }
            })
        };
        assert_eq!(xw(x.ge(y)), xb(|p, q| p >= q));
        assert_eq!(xw(x.lt(y)), xb(|p, q| p < q));
        assert_eq!(xw(x.eq(y)), xb(|p, q| p == q));
        let bits = |p: fn(f64, f64) -> bool| -> u32 {
            (0..K).map(|l| u32::from(p(a[l], b[l])) << l).sum()
        };
        assert_eq!(x.eq(y).bits(), bits(|p, q| p == q));
        assert_eq!(x.ge(y).and(x.eq(y)).bits(), bits(|p, q| p >= q && p == q));
        assert_eq!(x.ge(y).or(x.lt(y)).bits(), bits(|p, q| p >= q || p < q));
        assert_eq!(x.ge(y).and_not(x.eq(y)).bits(), bits(|p, q| p > q));
        same(
            t.ones(x.lt(y)).to_array(),
            f(|p, q| if p < q { 1.0 } else { 0.0 }),
        );
        same(t.splat(2.5).to_array(), [2.5; K]);
        let ints: [f64; K] = std::array::from_fn(|l| [3.0, -7.9, 1e10, 65.0][l % 4]);
        let want: [i32; K] = std::array::from_fn(|l| [3, -7, i32::MIN, 65][l % 4]);
        assert_eq!(t.load(&ints).to_i32(), want);
        let rows: Vec<[f64; 4]> = (0..K)
            .map(|l| [0, 1, 2, 3].map(|j| (4 * l + j) as f64))
            .collect();
        let refs: [&[f64; 4]; K] = std::array::from_fn(|l| &rows[l]);
        for (j, c) in t.columns(refs).iter().enumerate() {
            same(c.to_array(), std::array::from_fn(|l| (4 * l + j) as f64));
        }
    }

    /// Knuth's MMIX linear congruential generator from `s`.
    fn lcg(mut s: u64) -> impl FnMut() -> u64 {
        move || {
            s = s
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            s
        }
    }

    /// `add_where` and the `u64` lanes' round trip of `t` against the scalar reference, on
    /// random `f64` lanes mixed with edge cases (NaN as in the SFC's breakpoint padding,
    /// equal values as at a breakpoint, -0 against +0, infinities), under every comparison.
    fn check_u64<const K: usize, T: Isa<K>>(t: T) {
        let mut next = lcg(0x9e37_79b9_7f4a_7c15);
        let edge = [
            f64::NAN,
            0.0,
            -0.0,
            1.5,
            -1.5,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for _ in 0..2000 {
            let mut f = || -> f64 {
                let r = next();
                match r % 4 {
                    0 => edge[(r >> 8) as usize % edge.len()],
                    1 => [1.5, -1.5][(r >> 8) as usize % 2],
                    _ => ((r >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 8.0,
                }
            };
            let a: [f64; K] = std::array::from_fn(|_| f());
            let b: [f64; K] = std::array::from_fn(|_| f());
            let base: [u64; K] = std::array::from_fn(|_| next());
            let step: [u64; K] = std::array::from_fn(|l| [next(), next() % 64, 0, u64::MAX][l % 4]);
            let (x, y) = (t.load(&a), t.load(&b));
            let (u, o) = (t.load_u64(&base), t.load_u64(&step));
            assert_eq!(u.to_array(), base);
            let bits = |r: [f64; K]| r.map(f64::to_bits);
            let cap: [f64; K] = std::array::from_fn(|l| if a[l] > b[l] { b[l] } else { a[l] });
            let floor: [f64; K] = std::array::from_fn(|l| if a[l] < b[l] { b[l] } else { a[l] });
            assert_eq!(
                bits(x.at_most(y).to_array()),
                bits(cap),
                "{a:?} at most {b:?}"
            );
            assert_eq!(
                bits(x.at_least(y).to_array()),
                bits(floor),
                "{a:?} at least {b:?}"
            );
            type Pred = fn(f64, f64) -> bool;
            let preds: [(T::M, Pred); 4] = [
                (x.ge(y), |p, q| p >= q),
                (x.gt(y), |p, q| p > q),
                (x.lt(y), |p, q| p < q),
                (x.eq(y), |p, q| p == q),
            ];
            for (m, p) in preds {
                let want: [u64; K] = std::array::from_fn(|l| {
                    if p(a[l], b[l]) {
                        base[l].wrapping_add(step[l])
                    } else {
                        base[l]
                    }
                });
                assert_eq!(u.add_where(m, o).to_array(), want, "{a:?} vs {b:?}");
                let want: [u64; K] = std::array::from_fn(|l| {
                    let (s, d) = (a[l].to_bits(), b[l].to_bits());
                    if p(a[l], b[l]) {
                        s ^ d
                    } else {
                        s
                    }
                });
                let got = x.xor_where(m, y).to_array().map(f64::to_bits);
                assert_eq!(got, want, "{a:?} xor {b:?}");
            }
        }
    }

    /// `columns_at` of `t` against the tables read lane by lane: random tables of several
    /// lengths (NaN, -0 and infinities among the values, compared bit for bit), random
    /// indexes in bounds; an index at or beyond a table's end panics.
    fn check_rows<const K: usize, T: Isa<K>>(t: T) {
        let mut next = lcg(0x2545_f491_4f6c_dd1d);
        let special = [f64::NAN, -0.0, 0.0, f64::INFINITY, f64::NEG_INFINITY];
        let tables: Vec<Vec<[f64; 4]>> = (0..K)
            .map(|l| {
                (0..1 + (7 * l + 3) % 13)
                    .map(|_| {
                        [0; 4].map(|_| {
                            let r = next();
                            if r.is_multiple_of(5) {
                                special[(r >> 8) as usize % special.len()]
                            } else {
                                f64::from_bits(r >> 1)
                            }
                        })
                    })
                    .collect()
            })
            .collect();
        check_reads(
            t,
            &mut next,
            &tables,
            "",
            |r: &[f64; 4], j| r[j],
            |rt, idx| t.columns_at(rt, idx),
            // SAFETY: check_reads passes indexes below the tables' lengths only.
            |rt, idx| unsafe { t.columns_at_unchecked(rt, idx) },
        );
        // The same values as rows of eight.
        let wide: Vec<Vec<Row8>> = (0..K)
            .map(|l| {
                (0..1 + (5 * l + 2) % 11)
                    .map(|i| {
                        let (a, b) = (tables[l][i % tables[l].len()], tables[(l + 1) % K][0]);
                        Row8([a[0], a[1], a[2], a[3], b[3], b[2], b[1], b[0]])
                    })
                    .collect()
            })
            .collect();
        check_reads(
            t,
            &mut next,
            &wide,
            "wide ",
            |r: &Row8, j| r.0[j],
            |rt, idx| t.columns8_at(rt, idx),
            // SAFETY: check_reads passes indexes below the tables' lengths only.
            |rt, idx| unsafe { t.columns8_at_unchecked(rt, idx) },
        );
        // Rows of ten values (lane parameters) as ten columns, bit for bit.
        let rows: [[f64; 10]; K] = std::array::from_fn(|_| {
            [0; 10].map(|_| {
                let r = next();
                match r % 4 {
                    0 => special[(r >> 8) as usize % special.len()],
                    _ => (r >> 11) as f64 / (1u64 << 53) as f64 * 20.0 - 10.0,
                }
            })
        });
        let cols = t.columns_of(&rows);
        for (c, col) in cols.iter().enumerate() {
            let want: [u64; K] = std::array::from_fn(|l| rows[l][c].to_bits());
            assert_eq!(col.to_array().map(f64::to_bits), want, "column {c} of ten");
        }
    }

    /// 500 random in-bounds reads of the `K` tables by `checked` and `unchecked` against
    /// `value(row, j)` read lane by lane (bit for bit), then every index at or beyond a
    /// table's end panicking in `checked`; `what` prefixes "rows" in the messages.
    #[allow(clippy::too_many_arguments)]
    fn check_reads<const K: usize, const C: usize, R, T: Isa<K>>(
        t: T,
        next: &mut impl FnMut() -> u64,
        tables: &[Vec<R>],
        what: &str,
        value: impl Fn(&R, usize) -> f64,
        checked: impl Fn(&RowTables<'_, K, R>, T::U) -> [T::V; C],
        unchecked: impl Fn(&RowTables<'_, K, R>, T::U) -> [T::V; C],
    ) {
        let rt = RowTables::new(std::array::from_fn(|l| tables[l].as_slice()));
        for _ in 0..500 {
            let idx: [u64; K] = std::array::from_fn(|l| next() % tables[l].len() as u64);
            let (c, u) = (
                checked(&rt, t.load_u64(&idx)),
                unchecked(&rt, t.load_u64(&idx)),
            );
            for (j, (c, u)) in c.iter().zip(&u).enumerate() {
                let want: [u64; K] =
                    std::array::from_fn(|l| value(&tables[l][idx[l] as usize], j).to_bits());
                assert_eq!(
                    c.to_array().map(f64::to_bits),
                    want,
                    "column {j} of {what}rows {idx:?}"
                );
                assert_eq!(u.to_array().map(f64::to_bits), want, "unchecked column {j}");
            }
        }
        for l in 0..K {
            for bad in [tables[l].len() as u64, 1 << 63, u64::MAX] {
                let mut idx = [0; K];
                idx[l] = bad;
                let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    checked(&rt, t.load_u64(&idx)).map(|c| c.to_array())
                }));
                assert!(
                    r.is_err(),
                    "{what}row {bad} of a table of {}",
                    tables[l].len()
                );
            }
        }
    }

    #[test]
    fn portable_lanes_match_scalar_operations() {
        check_rows(Portable::<1>);
        check_rows(Portable::<4>);
        check_rows(Portable::<8>);
        check(Portable::<1>);
        check(Portable::<4>);
        check(Portable::<8>);
        check_u64(Portable::<1>);
        check_u64(Portable::<4>);
        check_u64(Portable::<8>);
    }

    /// Every check of the token `t`, if this processor has `isa`.
    fn check_all<const K: usize, T: Isa<K>>(t: Option<T>, isa: &str) {
        match t {
            Some(t) => {
                check(t);
                check_u64(t);
                check_rows(t);
            }
            None => eprintln!("no {isa} here: nothing to compare"),
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx2_lanes_match_scalar_operations() {
        check_all(Avx2::new(), "AVX2");
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx512_lanes_match_scalar_operations() {
        check_all(Avx512::new(), "AVX-512");
    }
}
