//! Explicit Runge-Kutta steps on a caller-defined state, fixed-step and adaptive (docs/simulation.md §7).
//!
//! The functions are generic over the state type and take the right-hand side as a closure
//! `f(stage, y)` so the simulator can look up precomputed references by stage index; they
//! are `#[inline(always)]`, so with the tableau a constant the stage loops unroll.

use crate::tableau::{EmbeddedTableau, Tableau};
use robot::Vector;
use std::ops::{Add, Mul};

/// A state an explicit integrator can advance (a vector space over f64, by value).
pub trait OdeState: Copy + Add<Output = Self> + Mul<f64, Output = Self> {
    /// Root-mean-square over components of `err_i / (atol + rtol * max(|a_i|, |b_i|))`,
    /// the error norm of Hairer-Norsett-Wanner (II.4.11).
    fn scaled_rms(err: &Self, a: &Self, b: &Self, rtol: f64, atol: f64) -> f64;
    /// Index of the first non-finite component, if any.
    fn first_non_finite(&self) -> Option<usize>;
}

impl OdeState for f64 {
    fn scaled_rms(err: &Self, a: &Self, b: &Self, rtol: f64, atol: f64) -> f64 {
        (err / (atol + rtol * a.abs().max(b.abs()))).abs()
    }
    fn first_non_finite(&self) -> Option<usize> {
        (!self.is_finite()).then_some(0)
    }
}

impl<const D: usize> OdeState for Vector<D> {
    fn scaled_rms(err: &Self, a: &Self, b: &Self, rtol: f64, atol: f64) -> f64 {
        let mut s = 0.0;
        for i in 0..D {
            let sc = atol + rtol * a[i].abs().max(b[i].abs());
            s += (err[i] / sc).powi(2);
        }
        (s / D as f64).sqrt()
    }
    fn first_non_finite(&self) -> Option<usize> {
        self.iter().position(|x| !x.is_finite())
    }
}

/// Mechanical state (q, q') of an `N`-joint arm, rad and rad/s; also its time derivative
/// (q', q'') when used as a stage slope.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State<const N: usize> {
    /// Joint angles (or, as a slope, velocities).
    pub q: Vector<N>,
    /// Joint velocities (or, as a slope, accelerations).
    pub v: Vector<N>,
}

impl<const N: usize> Add for State<N> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        State {
            q: self.q + o.q,
            v: self.v + o.v,
        }
    }
}

impl<const N: usize> Mul<f64> for State<N> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, s: f64) -> Self {
        State {
            q: self.q * s,
            v: self.v * s,
        }
    }
}

impl<const N: usize> OdeState for State<N> {
    fn scaled_rms(err: &Self, a: &Self, b: &Self, rtol: f64, atol: f64) -> f64 {
        let mut s = 0.0;
        for i in 0..N {
            let sq = atol + rtol * a.q[i].abs().max(b.q[i].abs());
            let sv = atol + rtol * a.v[i].abs().max(b.v[i].abs());
            s += (err.q[i] / sq).powi(2) + (err.v[i] / sv).powi(2);
        }
        (s / (2 * N) as f64).sqrt()
    }
    /// Index of the first joint whose angle or velocity is not finite.
    fn first_non_finite(&self) -> Option<usize> {
        (0..N).find(|&i| !(self.q[i].is_finite() && self.v[i].is_finite()))
    }
}

/// Stage inputs `y + h sum_j a_ij k_j` and slopes `k_i = f(i, ...)` for i = 1..S-1, given
/// `k[0] = f(0, y)`; returns all slopes.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // index loops mirror the tableau's sums
fn stages<T: OdeState, const S: usize>(
    tab: &Tableau<S>,
    h: f64,
    y: &T,
    k1: T,
    f: &mut impl FnMut(usize, &T) -> T,
) -> [T; S] {
    let mut k = [k1; S];
    for i in 1..S {
        let mut yi = *y;
        for j in 0..i {
            let a = tab.a[i][j];
            if a != 0.0 {
                yi = yi + k[j] * (h * a);
            }
        }
        k[i] = f(i, &yi);
    }
    k
}

/// One fixed step of an explicit method: returns `y + h sum_i b_i k_i`.
///
/// `k1` must be `f(0, y)` (the caller usually needs it anyway, e.g. to log the torque at
/// the step's start); `f(i, y_i)` is called for stages 1..S-1, in order, at times
/// `t + c_i h` (the caller maps the stage index to its time).
#[inline(always)]
#[allow(clippy::needless_range_loop)]
pub fn rk_step<T: OdeState, const S: usize>(
    tab: &Tableau<S>,
    h: f64,
    y: &T,
    k1: T,
    mut f: impl FnMut(usize, &T) -> T,
) -> T {
    let k = stages(tab, h, y, k1, &mut f);
    let mut out = *y;
    for i in 0..S {
        if tab.b[i] != 0.0 {
            out = out + k[i] * (h * tab.b[i]);
        }
    }
    out
}

/// A state the fixed-step DP5 step combines: `y + k a` componentwise, in one rounding per
/// operation (a multiply, then an add; never fused). Implemented for every [`OdeState`]
/// (one simulation) and by the lockstep loop for its lane sets (K simulations side by side).
pub trait Axpy: Copy {
    /// `self + k a`, componentwise.
    fn axpy(&self, k: &Self, a: f64) -> Self;
}

impl<T: OdeState> Axpy for T {
    #[inline(always)]
    fn axpy(&self, k: &Self, a: f64) -> Self {
        *self + *k * a
    }
}

/// `[q1, q2, q1', q2']` of the paper's 2-DOF fast path.
impl Axpy for [f64; 4] {
    #[inline(always)]
    fn axpy(&self, k: &Self, a: f64) -> Self {
        [
            self[0] + k[0] * a,
            self[1] + k[1] * a,
            self[2] + k[2] * a,
            self[3] + k[3] * a,
        ]
    }
}

/// `[q1, q2, q1', q2']` of K lockstep lanes, `[component][lane]`.
impl<const K: usize> Axpy for [[f64; K]; 4] {
    #[inline(always)]
    fn axpy(&self, k: &Self, a: f64) -> Self {
        let mut out = [[0.0; K]; 4];
        for i in 0..4 {
            for l in 0..K {
                out[i][l] = self[i][l] + k[i][l] * a;
            }
        }
        out
    }
}

/// The slopes of a closed loop at the stages of a step: `slope(i, y_i)` is f(t + c_i h, y_i)
/// for stage i = 1..=5 (stage 0 is the caller's `k1`). A trait rather than a closure so
/// that the lockstep loop's implementations inline into its `#[target_feature]` entries.
pub trait Slopes<Y> {
    /// The slope at stage `i` (1-based stage index of the tableau row) and state `y`.
    fn slope(&mut self, i: usize, y: &Y) -> Y;
}

impl<Y, F: FnMut(usize, &Y) -> Y> Slopes<Y> for F {
    #[inline(always)]
    fn slope(&mut self, i: usize, y: &Y) -> Y {
        self(i, y)
    }
}

/// The products `h a_ij` (nonzero, row by row) and `h b_i` (b_2 = 0 left out) of the
/// Dormand-Prince 5 tableau at step `h` s (docs/simulation.md §7), computed once per plan.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dp5Weights {
    /// `h a_ij` for rows 2..=6 of [`crate::tableau::DP_A`], row by row (15 values).
    pub a: [f64; 15],
    /// `h b_i` of [`crate::tableau::DP_B5`] for i = 1, 3, 4, 5, 6 (b_2 = 0).
    pub b: [f64; 5],
}

impl Dp5Weights {
    /// The weights at step `h` (s).
    pub fn new(h: f64) -> Self {
        use crate::tableau::{DP_A, DP_B5};
        let mut a = [0.0; 15];
        let mut n = 0;
        for (i, row) in DP_A.iter().enumerate().take(6).skip(1) {
            for &aij in &row[..i] {
                a[n] = h * aij;
                n += 1;
            }
        }
        let b = [
            h * DP_B5[0],
            h * DP_B5[2],
            h * DP_B5[3],
            h * DP_B5[4],
            h * DP_B5[5],
        ];
        Dp5Weights { a, b }
    }
}

/// One fixed Dormand-Prince 5 ("ode5") step from `y` with first slope `k1 = f(0, y)`:
/// `y + h sum_i b_i k_i`, the stage inputs `y + h sum_j a_ij k_j` summed left to right.
///
/// This is the only closed-loop DP5 step of the workspace: the simulator of any arm
/// (`Y` = [`State`]), the paper's 2-DOF fast path (`[f64; 4]`) and the lockstep loop of K
/// controllers (AVX2, AVX-512 or any other [`lanes::Isa`]) all take it, so they perform the same
/// operations in the same order and give the same bits. The same operations as
/// [`rk_step`] with [`crate::tableau::DP5`] (tested).
#[inline(always)]
pub fn dp5_step<Y: Axpy, F: Slopes<Y>>(w: &Dp5Weights, y: &Y, k1: &Y, f: &mut F) -> Y {
    let a = &w.a;
    let k2 = f.slope(1, &y.axpy(k1, a[0]));
    let k3 = f.slope(2, &y.axpy(k1, a[1]).axpy(&k2, a[2]));
    let k4 = f.slope(3, &y.axpy(k1, a[3]).axpy(&k2, a[4]).axpy(&k3, a[5]));
    let y5 = y
        .axpy(k1, a[6])
        .axpy(&k2, a[7])
        .axpy(&k3, a[8])
        .axpy(&k4, a[9]);
    let k5 = f.slope(4, &y5);
    let y6 = y
        .axpy(k1, a[10])
        .axpy(&k2, a[11])
        .axpy(&k3, a[12])
        .axpy(&k4, a[13])
        .axpy(&k5, a[14]);
    let k6 = f.slope(5, &y6);
    // b_2 = 0.
    let b = &w.b;
    y.axpy(k1, b[0])
        .axpy(&k3, b[1])
        .axpy(&k4, b[2])
        .axpy(&k5, b[3])
        .axpy(&k6, b[4])
}

/// [`rk_step`] with [`crate::tableau::RK4`] written out; identical results.
#[inline(always)]
pub fn rk4_step<T: OdeState>(h: f64, y: &T, k1: T, mut f: impl FnMut(usize, &T) -> T) -> T {
    use crate::tableau::RK4;
    let y = *y;
    let k2 = f(1, &(y + k1 * (h * RK4.a[1][0])));
    let k3 = f(2, &(y + k2 * (h * RK4.a[2][1])));
    let k4 = f(3, &(y + k3 * (h * RK4.a[3][2])));
    y + k1 * (h * RK4.b[0]) + k2 * (h * RK4.b[1]) + k3 * (h * RK4.b[2]) + k4 * (h * RK4.b[3])
}

/// One step of an embedded pair: `(y_new, err, k_last)` with `err = h sum (b - b_hat) k`
/// and `k_last` the last slope (for an FSAL pair, `f` at `(t + h, y_new)`).
#[inline(always)]
#[allow(clippy::needless_range_loop)]
pub fn rk_step_embedded<T: OdeState, const S: usize>(
    tab: &EmbeddedTableau<S>,
    h: f64,
    y: &T,
    k1: T,
    mut f: impl FnMut(usize, &T) -> T,
) -> (T, T, T) {
    let k = stages(&tab.tableau, h, y, k1, &mut f);
    let mut out = *y;
    let mut err = *y * 0.0;
    for i in 0..S {
        let b = tab.tableau.b[i];
        if b != 0.0 {
            out = out + k[i] * (h * b);
        }
        let db = b - tab.b_hat[i];
        if db != 0.0 {
            err = err + k[i] * (h * db);
        }
    }
    (out, err, k[S - 1])
}

/// Error-control settings of the adaptive integrator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerances {
    /// Relative tolerance (> 0).
    pub rtol: f64,
    /// Absolute tolerance (> 0), in the state's units.
    pub atol: f64,
    /// Smallest step size accepted before giving up, s.
    pub h_min: f64,
    /// Budget of accepted plus rejected steps over the whole run ([`MAX_ADAPTIVE_STEPS`] by
    /// default); beyond it [`advance_adaptive`] gives up.
    pub max_steps: u64,
}

/// Counters of an adaptive integration.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AdaptiveStats {
    /// Accepted steps.
    pub accepted: u64,
    /// Rejected steps.
    pub rejected: u64,
    /// Right-hand-side evaluations.
    pub evaluations: u64,
}

/// The step size fell below `h_min` at time `t` (s): typically a discontinuous right-hand
/// side (Coulomb friction's sgn(q') at q' = 0) or a stiff or diverging solution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepCollapse {
    /// Time at which no acceptable step was found, s.
    pub t: f64,
    /// The rejected step size, s.
    pub h: f64,
    /// True when the run gave up because it used its step budget ([`Tolerances::max_steps`]) (a crawl, e.g.
    /// the sgn(q') chatter of a sticking joint with a tiny `h_min`), not because h < h_min.
    pub budget_exhausted: bool,
}

/// Default budget of accepted plus rejected adaptive steps for one whole simulation (about a
/// second of work for the 2-DOF arm); beyond it [`advance_adaptive`] gives up instead of
/// crawling. A scenario may set another (`simulation.integrator.max_steps`).
pub const MAX_ADAPTIVE_STEPS: u64 = 2_000_000;

/// Advances `y` from `t0` to exactly `t1` (the span argument) with the FSAL pair `tab` (e.g.
/// [`crate::tableau::DP45`]) under error control, landing on `t1` by clamping the last step.
///
/// `f(t, y)` is the right-hand side. `h` is the step proposal in and out (carried across
/// calls so consecutive sample intervals keep the learned step size); the standard
/// controller `h *= clamp(0.9 err^{-1/(q+1)}, 0.2, 5)` is used, without growth right after a
/// rejection. Returns `(y(t1), f(t1, y(t1)))`.
pub fn advance_adaptive<T: OdeState, const S: usize>(
    tab: &EmbeddedTableau<S>,
    tol: &Tolerances,
    (t0, t1): (f64, f64),
    y0: T,
    h: &mut f64,
    stats: &mut AdaptiveStats,
    mut f: impl FnMut(f64, &T) -> T,
) -> Result<(T, T), StepCollapse> {
    let expo = 1.0 / f64::from(tab.order.min(tab.order_hat) + 1);
    let mut t = t0;
    let mut y = y0;
    let mut k1 = f(t, &y);
    stats.evaluations += 1;
    let mut rejected_last = false;
    loop {
        let remaining = t1 - t;
        if remaining <= 0.0 {
            return Ok((y, k1));
        }
        if stats.accepted + stats.rejected >= tol.max_steps {
            return Err(StepCollapse {
                t,
                h: *h,
                budget_exhausted: true,
            });
        }
        // Land exactly on t1; avoid a sliver step by stretching within 1e-9 relative.
        let last = *h >= remaining * (1.0 - 1e-9);
        let hs = if last { remaining } else { *h };
        let c = tab.tableau.c;
        let (y_new, err, k_last) = rk_step_embedded(tab, hs, &y, k1, |i, yi| f(t + c[i] * hs, yi));
        stats.evaluations += (S - 1) as u64;
        let e = T::scaled_rms(&err, &y, &y_new, tol.rtol, tol.atol);
        if e <= 1.0 {
            stats.accepted += 1;
            y = y_new;
            k1 = k_last;
            t = if last { t1 } else { t + hs };
            let fac = if e == 0.0 {
                5.0
            } else {
                (0.9 * e.powf(-expo)).clamp(0.2, 5.0)
            };
            let fac = if rejected_last { fac.min(1.0) } else { fac };
            // A clamped last step says nothing about the natural step size: keep h then.
            if !last || fac < 1.0 {
                *h = hs * fac;
            }
            rejected_last = false;
        } else {
            stats.rejected += 1;
            // NaN errors (a diverging stage) shrink the step as hard as allowed.
            let fac = if e.is_finite() {
                (0.9 * e.powf(-expo)).clamp(0.2, 1.0)
            } else {
                0.2
            };
            *h = hs * fac;
            rejected_last = true;
            if *h < tol.h_min {
                return Err(StepCollapse {
                    t,
                    h: *h,
                    budget_exhausted: false,
                });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tableau::{DP45, DP5, RK4};

    /// y' = y cos t, y(0) = 1: y = exp(sin t). Nonautonomous, so the nodes c_i matter.
    fn integrate<const S: usize>(tab: &Tableau<S>, n: usize, t_end: f64) -> f64 {
        let h = t_end / n as f64;
        let mut y = 1.0_f64;
        for k in 0..n {
            let t = k as f64 * h;
            let k1 = y * t.cos();
            y = rk_step(tab, h, &y, k1, |i, yi| yi * (t + tab.c[i] * h).cos());
        }
        y
    }

    fn observed_order<const S: usize>(tab: &Tableau<S>, n: usize) -> f64 {
        let exact = 2.0_f64.sin().exp();
        let e1 = (integrate(tab, n, 2.0) - exact).abs();
        let e2 = (integrate(tab, 2 * n, 2.0) - exact).abs();
        (e1 / e2).log2()
    }

    #[test]
    fn convergence_orders() {
        let p5 = observed_order(&DP5, 20);
        assert!((4.7..5.4).contains(&p5), "DP5 order {p5}");
        let p4 = observed_order(&RK4, 20);
        assert!((3.8..4.3).contains(&p4), "RK4 order {p4}");
        // The embedded 4th-order solution on its own.
        let b4 = Tableau {
            c: DP45.tableau.c,
            a: DP45.tableau.a,
            b: DP45.b_hat,
        };
        let p4h = observed_order(&b4, 80);
        assert!((3.7..4.5).contains(&p4h), "DP4 order {p4h}");
    }

    #[test]
    fn unrolled_steps_equal_the_generic_ones() {
        let mut f =
            |i: usize, y: &Vector<2>| Vector::<2>::new(y[1] * (1.0 + i as f64), -y[0].sin());
        let y = Vector::<2>::new(0.3, -1.2);
        let h = 0.05;
        assert_eq!(
            dp5_step(&Dp5Weights::new(h), &y, &f(0, &y), &mut f),
            rk_step(&DP5, h, &y, f(0, &y), f)
        );
        assert_eq!(
            rk4_step(h, &y, f(0, &y), f),
            rk_step(&RK4, h, &y, f(0, &y), f)
        );
    }

    #[test]
    fn dp5_weights_match_the_fsal_row() {
        // The fixed-step DP5 result equals the 7th stage's input of the pair.
        let y = 0.7_f64;
        let h = 0.1;
        let f = |_: usize, y: &f64| y * y - 1.0;
        let a = rk_step(&DP5, h, &y, f(0, &y), f);
        let (b, _, _) = rk_step_embedded(&DP45, h, &y, f(0, &y), f);
        assert!((a - b).abs() < 1e-15);
    }

    #[test]
    fn adaptive_meets_tolerance_and_lands_on_targets() {
        let tol = Tolerances {
            rtol: 1e-10,
            atol: 1e-12,
            h_min: 1e-12,
            max_steps: MAX_ADAPTIVE_STEPS,
        };
        let mut h = 0.1;
        let mut stats = AdaptiveStats::default();
        let mut y = 1.0_f64;
        let mut t = 0.0;
        for k in 1..=8 {
            let t1 = 0.25 * f64::from(k);
            let (yn, _) = advance_adaptive(&DP45, &tol, (t, t1), y, &mut h, &mut stats, |t, y| {
                y * t.cos()
            })
            .unwrap();
            y = yn;
            t = t1;
        }
        assert_eq!(t, 2.0);
        assert!((y - 2.0_f64.sin().exp()).abs() < 1e-8, "{y}");
        assert!(stats.accepted > 8 && stats.evaluations > 6 * stats.accepted);
    }

    #[test]
    fn adaptive_reports_collapse_at_a_discontinuity() {
        // y' = -sgn(y) - y: the solution reaches 0 and then chatters about it; no step size
        // meets a tight tolerance there.
        let tol = Tolerances {
            rtol: 1e-12,
            atol: 1e-14,
            h_min: 1e-6,
            max_steps: MAX_ADAPTIVE_STEPS,
        };
        let mut h = 0.01;
        let mut stats = AdaptiveStats::default();
        let r = advance_adaptive(
            &DP45,
            &tol,
            (0.0, 2.0),
            0.5_f64,
            &mut h,
            &mut stats,
            |_, y| -robot::model::sgn(*y) - y,
        );
        let e = r.unwrap_err();
        assert!(e.h < 1e-6 && e.t > 0.3 && e.t < 0.5, "{e:?}");
    }
}
