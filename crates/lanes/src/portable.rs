//! The portable implementation: [`Portable`], [`Lanes`], [`LanesU64`], [`LaneMask`]: K lanes as plain
//! arrays, each method a loop of the scalar operation, for processors without AVX2, for
//! laws without a vector form, and as the reference the x86 implementations are tested
//! against. The same code written against [`Isa`] runs here unchanged, with the same bits.

// Index loops over the lanes, as the scalar code they stand for reads.
#![allow(clippy::needless_range_loop)]

use crate::{Isa, Mask, Vf64, Vu64};

/// The portable instruction set with K lanes (always present; zero-sized).
#[derive(Clone, Copy, Debug, Default)]
pub struct Portable<const K: usize>;

/// K `f64` lanes in an array.
#[derive(Clone, Copy, Debug)]
pub struct Lanes<const K: usize>(pub [f64; K]);

/// K `u64` lanes in an array.
#[derive(Clone, Copy, Debug)]
pub struct LanesU64<const K: usize>(pub [u64; K]);

/// The result of a lane-wise comparison of [`Lanes`].
#[derive(Clone, Copy, Debug)]
pub struct LaneMask<const K: usize>([bool; K]);

impl<const K: usize> Isa<K> for Portable<K> {
    type V = Lanes<K>;
    type M = LaneMask<K>;
    type U = LanesU64<K>;

    #[inline(always)]
    fn splat(self, x: f64) -> Lanes<K> {
        Lanes([x; K])
    }

    #[inline(always)]
    fn load(self, a: &[f64; K]) -> Lanes<K> {
        Lanes(*a)
    }

    #[inline(always)]
    fn load_u64(self, a: &[u64; K]) -> LanesU64<K> {
        LanesU64(*a)
    }

    #[inline(always)]
    fn ones(self, m: LaneMask<K>) -> Lanes<K> {
        let mut out = [0.0; K];
        for l in 0..K {
            if m.0[l] {
                out[l] = 1.0;
            }
        }
        Lanes(out)
    }

    #[inline(always)]
    fn columns(self, rows: [&[f64; 4]; K]) -> [Lanes<K>; 4] {
        let mut out = [Lanes([0.0; K]); 4];
        for (l, row) in rows.iter().enumerate() {
            for j in 0..4 {
                out[j].0[l] = row[j];
            }
        }
        out
    }
}

/// `$name(self, o)`: `$op` lane by lane, into `$wrap` (lanes starting at `$zero`).
macro_rules! portable_ops {
    ($wrap:ident, $zero:expr; $($name:ident $op:tt),*) => {
        $(
            #[inline(always)]
            fn $name(self, o: Self) -> $wrap<K> {
                let mut out = [$zero; K];
                for l in 0..K {
                    out[l] = self.0[l] $op o.0[l];
                }
                $wrap(out)
            }
        )*
    };
}

impl<const K: usize> Vf64<K> for Lanes<K> {
    type M = LaneMask<K>;

    portable_ops!(Lanes, 0.0; add +, sub -, mul *, div /);
    portable_ops!(LaneMask, false; ge >=, gt >, lt <, eq ==);

    #[inline(always)]
    fn abs(self) -> Self {
        Lanes(self.0.map(f64::abs))
    }

    #[inline(always)]
    fn sqrt(self) -> Self {
        Lanes(self.0.map(f64::sqrt))
    }

    #[inline(always)]
    fn copysign(self, sign: Self) -> Self {
        let mut out = self.0;
        for l in 0..K {
            out[l] = out[l].copysign(sign.0[l]);
        }
        Lanes(out)
    }

    #[inline(always)]
    fn select(m: LaneMask<K>, a: Self, b: Self) -> Self {
        let mut out = b.0;
        for l in 0..K {
            if m.0[l] {
                out[l] = a.0[l];
            }
        }
        Lanes(out)
    }

    #[inline(always)]
    fn xor_where(self, m: LaneMask<K>, d: Self) -> Self {
        let mut out = self.0;
        for l in 0..K {
            if m.0[l] {
                out[l] = f64::from_bits(out[l].to_bits() ^ d.0[l].to_bits());
            }
        }
        Lanes(out)
    }

    #[inline(always)]
    fn at_most(self, hi: Self) -> Self {
        let mut out = self.0;
        for l in 0..K {
            if out[l] > hi.0[l] {
                out[l] = hi.0[l];
            }
        }
        Lanes(out)
    }

    #[inline(always)]
    fn at_least(self, lo: Self) -> Self {
        let mut out = self.0;
        for l in 0..K {
            if out[l] < lo.0[l] {
                out[l] = lo.0[l];
            }
        }
        Lanes(out)
    }

    #[inline(always)]
    fn to_array(self) -> [f64; K] {
        self.0
    }

    /// As the x86 truncating conversion: `x as i32` in range, `i32::MIN` for NaN and
    /// values outside (-2^31 - 1, 2^31).
    #[inline(always)]
    fn to_i32(self) -> [i32; K] {
        let mut out = [i32::MIN; K];
        for l in 0..K {
            let x = self.0[l];
            if x > -2_147_483_649.0 && x < 2_147_483_648.0 {
                out[l] = x as i32;
            }
        }
        out
    }
}

impl<const K: usize> Vu64<K> for LanesU64<K> {
    type M = LaneMask<K>;

    #[inline(always)]
    fn add_where(self, m: LaneMask<K>, o: Self) -> Self {
        let mut out = self.0;
        for l in 0..K {
            if m.0[l] {
                out[l] = out[l].wrapping_add(o.0[l]);
            }
        }
        LanesU64(out)
    }

    #[inline(always)]
    fn to_array(self) -> [u64; K] {
        self.0
    }
}

impl<const K: usize> Mask for LaneMask<K> {
    #[inline(always)]
    fn bits(self) -> u32 {
        let mut b = 0;
        for l in 0..K {
            b |= u32::from(self.0[l]) << l;
        }
        b
    }

    #[inline(always)]
    fn and(self, o: Self) -> Self {
        let mut out = self.0;
        for l in 0..K {
            out[l] &= o.0[l];
        }
        LaneMask(out)
    }

    #[inline(always)]
    fn or(self, o: Self) -> Self {
        let mut out = self.0;
        for l in 0..K {
            out[l] |= o.0[l];
        }
        LaneMask(out)
    }

    #[inline(always)]
    fn and_not(self, o: Self) -> Self {
        let mut out = self.0;
        for l in 0..K {
            out[l] &= !o.0[l];
        }
        LaneMask(out)
    }
}
