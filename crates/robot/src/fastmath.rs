//! Inlinable `sin_cos` with one shared range reduction, for the simulation's inner loop.
//!
//! `f64::sin_cos` calls the C library's `sin` and `cos` separately (two range reductions, two
//! opaque calls). The forward dynamics of the arm needs both for two angles at every stage, so
//! this module reduces once by pi/2 (three-part Cody-Waite) and evaluates the FreeBSD msun
//! kernels `__kernel_sin` / `__kernel_cos` (minimax on [-pi/4, pi/4], error below 1 ulp) on
//! the reduced argument. Arguments beyond [`REDUCTION_LIMIT`] (and non-finite ones) fall back
//! to the standard library, so the result is always within a few ulp of `f64::sin_cos`.

// The literals are fdlibm's, digit for digit, so they can be checked against the source.
#![allow(clippy::excessive_precision)]

use lanes::{Isa, Lanes, Mask, Portable, Vf64};

/// Largest |x| (rad) reduced here; beyond it the standard library is used.
pub const REDUCTION_LIMIT: f64 = 1.0e5;

// pi/2 split into parts: PIO2_1 has 33 significant bits, so n * PIO2_1 is exact for
// |n| < 2^20 (fdlibm e_rem_pio2.c).
const PIO2_1: f64 = 1.570_796_326_734_125_614_17e+00;
const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11;
const PIO2_2T: f64 = 2.022_266_248_795_950_631_54e-21;
const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;
const INV_PIO2: f64 = std::f64::consts::FRAC_2_PI;

// __kernel_sin coefficients (FreeBSD k_sin.c).
const S1: f64 = -1.666_666_666_666_663_243_48e-01;
const S2: f64 = 8.333_333_333_322_489_461_24e-03;
const S3: f64 = -1.984_126_982_985_794_931_34e-04;
const S4: f64 = 2.755_731_370_707_006_767_89e-06;
const S5: f64 = -2.505_076_025_340_686_341_95e-08;
const S6: f64 = 1.589_690_995_211_550_102_21e-10;
// __kernel_cos coefficients (FreeBSD k_cos.c).
const C1: f64 = 4.166_666_666_666_660_190_37e-02;
const C2: f64 = -1.388_888_888_887_410_957_49e-03;
const C3: f64 = 2.480_158_728_947_672_941_78e-05;
const C4: f64 = -2.755_731_435_139_066_330_35e-07;
const C5: f64 = 2.087_572_321_298_174_827_90e-09;
const C6: f64 = -1.135_964_755_778_819_482_65e-11;

/// sin of reduced arguments `x + y` lane-wise (|x + y| <= pi/4, y the tail of the
/// reduction): fdlibm's `__kernel_sin`, operation for operation.
#[inline(always)]
fn kernel_sin<T: Isa<K>, const K: usize>(v: T, x: T::V, y: T::V) -> T::V {
    let z = x.mul(x);
    let w = z.mul(z);
    let r = v
        .splat(S2)
        .add(z.mul(v.splat(S3).add(z.mul(v.splat(S4)))))
        .add(z.mul(w).mul(v.splat(S5).add(z.mul(v.splat(S6)))));
    let p = z.mul(x);
    let inner = z.mul(v.splat(0.5).mul(y).sub(p.mul(r))).sub(y);
    x.sub(inner.sub(p.mul(v.splat(S1))))
}

/// cos of reduced arguments `x + y` lane-wise (|x + y| <= pi/4): fdlibm's `__kernel_cos`.
#[inline(always)]
fn kernel_cos<T: Isa<K>, const K: usize>(v: T, x: T::V, y: T::V) -> T::V {
    let z = x.mul(x);
    let w = z.mul(z);
    let r = z
        .mul(v.splat(C1).add(z.mul(v.splat(C2).add(z.mul(v.splat(C3))))))
        .add(
            w.mul(w)
                .mul(v.splat(C4).add(z.mul(v.splat(C5).add(z.mul(v.splat(C6)))))),
        );
    let hz = v.splat(0.5).mul(z);
    let one = v.splat(1.0);
    let w1 = one.sub(hz);
    w1.add(one.sub(w1).sub(hz).add(z.mul(r).sub(x.mul(y))))
}

/// `(sin x, cos x)` of K lanes of `x` (rad), for any instruction set: one reduction by pi/2
/// (`n` = nearest integer to x / (pi/2), two rounds of fdlibm's medium-size reduction, good
/// to about 118 bits), the msun kernels on the reduced argument, and branch-free quadrant
/// selection (n mod 4: an odd quadrant swaps sin and cos, sin is negated in quadrants 2
/// and 3, cos in 1 and 2). Lanes that are NaN or beyond [`REDUCTION_LIMIT`] are recomputed
/// by the standard library. [`sin_cos`] and [`sin_cos2`] are its one- and two-lane
/// [`lanes::Portable`] cases, so the SIMD loops and the scalar code share every bit.
#[inline(always)]
pub fn sin_cos_v<T: Isa<K>, const K: usize>(v: T, x: T::V) -> (T::V, T::V) {
    let magic = v.splat(ROUND_MAGIC);
    // Round to nearest with the 1.5 * 2^52 trick (`f64::round` is a libm call on baseline
    // x86-64); |n| < 2^17 in range, so n * PIO2_1 is exact.
    let n = x.mul(v.splat(INV_PIO2)).add(magic).sub(magic);
    let t = x.sub(n.mul(v.splat(PIO2_1)));
    let w = n.mul(v.splat(PIO2_2));
    let r = t.sub(w);
    let w = n.mul(v.splat(PIO2_2T)).sub(t.sub(r).sub(w));
    let hi = r.sub(w);
    let lo = r.sub(hi).sub(w);
    let ks = kernel_sin(v, hi, lo);
    let kc = kernel_cos(v, hi, lo);
    // n - 4 round(n / 4) is exact: 0, 1, +-2 or -1 for n mod 4 = 0, 1, 2, 3.
    let m = n.sub(v.splat(4.0).mul(n.mul(v.splat(0.25)).add(magic).sub(magic)));
    let am = m.abs();
    let one = am.eq(v.splat(1.0));
    let two = am.eq(v.splat(2.0));
    let swap = one;
    let neg_s = two.or(m.eq(v.splat(-1.0)));
    let neg_c = two.or(m.eq(v.splat(1.0)));
    // -x as x * -1: the sign flip, exactly.
    let minus = v.splat(-1.0);
    let s = v.select(swap, kc, ks);
    let c = v.select(swap, ks, kc);
    let s = v.select(neg_s, s.mul(minus), s);
    let c = v.select(neg_c, c.mul(minus), c);
    // |x| <= REDUCTION_LIMIT as REDUCTION_LIMIT >= |x|: false for NaN.
    let all = (1_u32 << K) - 1;
    let ok = v.splat(REDUCTION_LIMIT).ge(x.abs()).bits();
    if ok == all {
        return (s, c);
    }
    let (xa, mut sa, mut ca) = (x.to_array(), s.to_array(), c.to_array());
    for l in 0..K {
        if ok & (1 << l) == 0 {
            (sa[l], ca[l]) = xa[l].sin_cos();
        }
    }
    (v.load(&sa), v.load(&ca))
}

/// `(sin x, cos x)` for x in rad; within a few ulp of `f64::sin_cos` (tested): the one-lane
/// case of [`sin_cos_v`].
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let (s, c) = sin_cos_v(Portable::<1>, Lanes([x]));
    (s.0[0], c.0[0])
}

/// `([sin x0, sin x1], [cos x0, cos x1])`: [`sin_cos`] of two angles, as the two-lane case
/// of [`sin_cos_v`] (both angles' kernels in one SIMD register where the compiler can).
#[inline(always)]
pub fn sin_cos2(x: [f64; 2]) -> ([f64; 2], [f64; 2]) {
    let (s, c) = sin_cos_v(Portable::<2>, Lanes(x));
    (s.0, c.0)
}

/// Largest |x - x0| (rad) for which [`sin_cos2_near`] rotates instead of reducing.
pub const NEAR_LIMIT: f64 = 0.0625;

// Taylor coefficients of sin and cos about 0 (1/3!, 1/5!, 1/7! and 1/2!, ..., 1/8!).
const T_S1: f64 = -1.0 / 6.0;
const T_S2: f64 = 1.0 / 120.0;
const T_S3: f64 = -1.0 / 5040.0;
const T_C1: f64 = -0.5;
const T_C2: f64 = 1.0 / 24.0;
const T_C3: f64 = -1.0 / 720.0;
const T_C4: f64 = 1.0 / 40320.0;

/// [`sin_cos2`] of `x` given `(s0, c0) = sin_cos2(x0)` of a nearby point: for
/// |x_i - x0_i| <= [`NEAR_LIMIT`] by the angle sum, `sin x = s0 cos d + c0 sin d`,
/// `cos x = c0 cos d - s0 sin d` with `d = x - x0` and sin d, cos d from their Taylor series
/// (truncation below 2^-54 for |d| <= 1/16: the next terms are d^9/9! and d^10/10!), so
/// no range reduction and no quadrant selection; otherwise (or for NaN) [`sin_cos2`].
/// Absolute error within a few ulp(1) of `f64::sin_cos` (tested).
///
/// The simulator's Runge-Kutta stages move the joint angles by a few milliradians from
/// the step's start, where the full [`sin_cos2`] is evaluated once.
#[inline(always)]
pub fn sin_cos2_near(
    x: [f64; 2],
    x0: [f64; 2],
    (s0, c0): ([f64; 2], [f64; 2]),
) -> ([f64; 2], [f64; 2]) {
    let v = lanes::Portable::<1>;
    let one = |x: [f64; 2]| [lanes::Lanes([x[0]]), lanes::Lanes([x[1]])];
    let (s, c) = sin_cos2_near_v(v, one(x), one(x0), (one(s0), one(c0)));
    ([s[0].0[0], s[1].0[0]], [c[0].0[0], c[1].0[0]])
}

/// [`sin_cos2_near`] in K lanes of any instruction set ([`lanes`]; `x[i]`: angle i of every
/// lane, rad; the scalar function is its one-lane [`lanes::Portable`] case); lanes beyond
/// [`NEAR_LIMIT`] (or NaN) fall back to [`sin_cos2`].
#[inline(always)]
pub fn sin_cos2_near_v<T: Isa<K>, const K: usize>(
    v: T,
    x: [T::V; 2],
    x0: [T::V; 2],
    (s0, c0): ([T::V; 2], [T::V; 2]),
) -> ([T::V; 2], [T::V; 2]) {
    let lim = v.splat(NEAR_LIMIT);
    let all = (1_u32 << K) - 1;
    let mut near = all;
    let mut s = [v.splat(0.0); 2];
    let mut c = [v.splat(0.0); 2];
    for i in 0..2 {
        let d = x[i].sub(x0[i]);
        // |d| <= NEAR_LIMIT as NEAR_LIMIT >= |d|: false for NaN, as in the scalar test.
        near &= lim.ge(d.abs()).bits();
        let z = d.mul(d);
        let ps = v
            .splat(T_S1)
            .add(z.mul(v.splat(T_S2).add(z.mul(v.splat(T_S3)))));
        let sd = d.add(d.mul(z).mul(ps));
        let pc = v.splat(T_C1).add(
            z.mul(
                v.splat(T_C2)
                    .add(z.mul(v.splat(T_C3).add(z.mul(v.splat(T_C4))))),
            ),
        );
        let cd = v.splat(1.0).add(z.mul(pc));
        s[i] = s0[i].mul(cd).add(c0[i].mul(sd));
        c[i] = c0[i].mul(cd).sub(s0[i].mul(sd));
    }
    if near != all {
        let xa = [x[0].to_array(), x[1].to_array()];
        let mut sa = [s[0].to_array(), s[1].to_array()];
        let mut ca = [c[0].to_array(), c[1].to_array()];
        for l in 0..K {
            if near & (1 << l) == 0 {
                let (sl, cl) = sin_cos2([xa[0][l], xa[1][l]]);
                for i in 0..2 {
                    sa[i][l] = sl[i];
                    ca[i][l] = cl[i];
                }
            }
        }
        s = [v.load(&sa[0]), v.load(&sa[1])];
        c = [v.load(&ca[0]), v.load(&ca[1])];
    }
    (s, c)
}

/// [`sin_cos2`] of each of K lanes' two angles (`q[i]`: angle i, rad), in vectors
/// ([`sin_cos_v`] per angle).
#[inline(always)]
pub fn sin_cos2_v<T: Isa<K>, const K: usize>(v: T, q: [T::V; 2]) -> ([T::V; 2], [T::V; 2]) {
    let (s0, c0) = sin_cos_v(v, q[0]);
    let (s1, c1) = sin_cos_v(v, q[1]);
    ([s0, s1], [c0, c1])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulps(a: f64, b: f64) -> f64 {
        (a - b).abs() / (f64::EPSILON * b.abs().max(f64::MIN_POSITIVE))
    }

    /// fdlibm's scalar formulation, as an independent reference for the lane-wise one: the
    /// same reduction and kernels, the quadrant by `match` on `n as i64 & 3`.
    fn sin_cos_fdlibm(x: f64) -> (f64, f64) {
        if x.is_nan() || x.abs() > REDUCTION_LIMIT {
            return x.sin_cos();
        }
        let ksin = |x: f64, y: f64| {
            let z = x * x;
            let w = z * z;
            let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
            let v = z * x;
            x - ((z * (0.5 * y - v * r) - y) - v * S1)
        };
        let kcos = |x: f64, y: f64| {
            let z = x * x;
            let w = z * z;
            let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
            let hz = 0.5 * z;
            let w1 = 1.0 - hz;
            w1 + (((1.0 - w1) - hz) + (z * r - x * y))
        };
        let n = (x * INV_PIO2 + ROUND_MAGIC) - ROUND_MAGIC;
        let t = x - n * PIO2_1;
        let w = n * PIO2_2;
        let r = t - w;
        let w = n * PIO2_2T - ((t - r) - w);
        let hi = r - w;
        let lo = (r - hi) - w;
        let (s, c) = (ksin(hi, lo), kcos(hi, lo));
        match (n as i64) & 3 {
            0 => (s, c),
            1 => (c, -s),
            2 => (-s, -c),
            _ => (-c, s),
        }
    }

    /// Arguments around every quadrant boundary and zero, both signs, and the fallbacks.
    fn hard_arguments() -> Vec<f64> {
        let mut xs = vec![
            0.0,
            -0.0,
            1e-300,
            -1e-300,
            f64::NAN,
            f64::INFINITY,
            1e5,
            1.0000001e5,
            -3e7,
        ];
        for k in -700_i32..700 {
            let x = f64::from(k) * std::f64::consts::FRAC_PI_4;
            for dx in [-1e-9, -1e-15, 0.0, 1e-15, 1e-9, 0.3] {
                xs.push(x + dx);
            }
        }
        xs
    }

    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    #[test]
    fn lane_forms_are_bitwise_the_scalar_fdlibm_formulation() {
        let xs = hard_arguments();
        for &x in &xs {
            let (s, c) = sin_cos(x);
            let (s0, c0) = sin_cos_fdlibm(x);
            assert!(
                same(s, s0) && same(c, c0),
                "sin_cos({x:e}): {s:e} {c:e} vs {s0:e} {c0:e}"
            );
        }
        for w in xs.windows(2) {
            let (s, c) = sin_cos2([w[0], w[1]]);
            for i in 0..2 {
                let (s0, c0) = sin_cos_fdlibm(w[i]);
                assert!(
                    same(s[i], s0) && same(c[i], c0),
                    "sin_cos2 lane {i} of {w:?}"
                );
            }
        }
        #[cfg(target_arch = "x86_64")]
        {
            fn check<T: Isa<K>, const K: usize>(t: T, xs: &[f64]) {
                for chunk in xs.chunks_exact(K) {
                    let a: [f64; K] = std::array::from_fn(|l| chunk[l]);
                    let (s, c) = sin_cos_v(t, t.load(&a));
                    let (s, c) = (s.to_array(), c.to_array());
                    for l in 0..K {
                        let (s0, c0) = sin_cos_fdlibm(a[l]);
                        assert!(same(s[l], s0) && same(c[l], c0), "lane {l} of {a:?}");
                    }
                }
            }
            if let Some(t) = lanes::Avx2::new() {
                check(t, &xs);
            }
            if let Some(t) = lanes::Avx512::new() {
                check(t, &xs);
            }
        }
    }

    #[test]
    fn agrees_with_std_over_a_wide_range() {
        // Deterministic sweep incl. points next to multiples of pi/2, where reduction is hardest.
        let mut worst = 0.0_f64;
        let mut x = -2000.0;
        while x < 2000.0 {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            // Absolute error relative to 1 (what matters for the dynamics), in ulps of 1.
            worst = worst.max(((s - s0).abs()).max((c - c0).abs()) / f64::EPSILON);
            x += 0.012_345_678_9;
        }
        assert!(worst <= 2.0, "worst absolute error {worst} ulp(1)");
        for k in -2000_i32..2000 {
            let x = f64::from(k) * std::f64::consts::FRAC_PI_2;
            for dx in [-1e-9, 0.0, 1e-9] {
                let (s, c) = sin_cos(x + dx);
                let (s0, c0) = (x + dx).sin_cos();
                assert!((s - s0).abs() <= 4.0 * f64::EPSILON, "sin({})", x + dx);
                assert!((c - c0).abs() <= 4.0 * f64::EPSILON, "cos({})", x + dx);
            }
        }
    }

    #[test]
    fn relative_accuracy_near_small_arguments() {
        for x in [1e-300, 1e-20, 1e-8, 1e-3, 0.3, 0.785, -0.785, 1.0] {
            let (s, c) = sin_cos(x);
            assert!(ulps(s, x.sin()) <= 1.0, "sin({x}) = {s} vs {}", x.sin());
            assert!(ulps(c, x.cos()) <= 1.0, "cos({x})");
        }
        let (s, c) = sin_cos(0.0);
        assert_eq!((s, c), (0.0, 1.0));
    }

    #[test]
    fn two_angle_version_matches() {
        let mut x = -50.0;
        while x < 50.0 {
            let y = 0.37 * x + 1.1;
            let (s, c) = sin_cos2([x, y]);
            assert_eq!((s[0], c[0]), sin_cos(x));
            assert_eq!((s[1], c[1]), sin_cos(y));
            x += 0.0123;
        }
        let (s, c) = sin_cos2([1e6, 0.5]);
        assert_eq!((s[0], c[0]), 1e6_f64.sin_cos());
        assert_eq!((s[1], c[1]), sin_cos(0.5));
    }

    #[test]
    fn fallback_for_large_and_non_finite() {
        assert_eq!(sin_cos(1e10), 1e10_f64.sin_cos());
        assert!(sin_cos(f64::NAN).0.is_nan());
        assert!(sin_cos(f64::INFINITY).1.is_nan());
    }

    #[test]
    fn near_version_matches_std() {
        let mut worst = 0.0_f64;
        let mut x0 = -20.0;
        while x0 < 20.0 {
            let base = sin_cos2([x0, -0.7 * x0]);
            for d in [
                -0.0625, -0.03, -1e-3, -1e-12, 0.0, 2e-9, 0.011, 0.05, 0.0625,
            ] {
                let x = [x0 + d, -0.7 * x0 - 0.5 * d];
                let (s, c) = sin_cos2_near(x, [x0, -0.7 * x0], base);
                for i in 0..2 {
                    let (s_ref, c_ref) = x[i].sin_cos();
                    worst = worst.max((s[i] - s_ref).abs().max((c[i] - c_ref).abs()));
                }
            }
            x0 += 0.0173;
        }
        assert!(worst <= 3.0 * f64::EPSILON, "worst absolute error {worst}");
        // Beyond the limit, and NaN: the full evaluation.
        let base = sin_cos2([0.0, 1.0]);
        assert_eq!(
            sin_cos2_near([0.2, 1.0], [0.0, 1.0], base),
            sin_cos2([0.2, 1.0])
        );
        let (s, c) = sin_cos2_near([f64::NAN, 1.0], [0.0, 1.0], base);
        assert!(s[0].is_nan() && c[0].is_nan() && s[1] == sin_cos(1.0).0);
    }
}
