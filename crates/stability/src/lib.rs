//! Stability certificate of Theorem 1 (70)-(72) and the sensitivity bound (110) (docs/stability.md §5).
//!
//! The robot constants are found by seeded random sampling plus a local pattern search
//! (deterministic for a given [`SamplingSettings`]). A sampled supremum is a *lower*
//! estimate of the true supremum (a sampled infimum an upper estimate): every value here is
//! reported as an [`Estimate`] with the number of samples, never as a proven bound.
//!
//! Assumptions where the paper is terse (also listed in the reports):
//! - Revolute joints: M, C, g are 2 pi-periodic in q, so q and q~ are searched in [-pi, pi]^n.
//! - (10) is met with the split `h = h_p(t, q~) + C(q, q~') qd'` of (7), q = qd - q~ (C is
//!   linear in its second argument): `||C(q, q~') qd'|| <= k_C1 ||qd'||_M ||q~'||`, so
//!   `k_h1 = k_C1 ||qd'||_M` (Kelly-Santibanez-Loria's choice) and
//!   `k_h2 = sup_{t, q~} ||h_p|| / ||tanh q~||` with
//!   `h_p = [M(qd) - M(q)] qd'' + [C(qd, qd') - C(q, qd')] qd' + g(qd) - g(q)`.
//! - The time range of the sup over t is the scenario's [0, T].
//! - Margins of (70)-(71) have different units; gamma maximises the smaller *relative*
//!   margin `(lhs - rhs) / max(|lhs|, |rhs|)`.
//! - (110): the matrices (97), (100), (105) are not reproduced in our reference; they are reconstructed (docs/decisions.md §10.13)
//!   from the Lyapunov function `V = 1/2 q~'^T M q~' + sum_i int_0^{q~_i} phi_i(s, 0) ds +
//!   gamma tanh(q~)^T M q~'` whose positivity is (72) and whose derivative's negativity is
//!   (70)-(71), in `w = [||q~||, ||q~'||]` on the ball ||w|| <= r, with
//!   `eps ||q~|| <= ||tanh q~|| <= ||q~||`, eps = tanh(r)/r:
//!   `Q1D = 1/2 [[eps^2 lmin{B}, -gamma lmax{M}], [-gamma lmax{M}, lmin{M}]]`,
//!   `Q2D = [[eps^2 gamma (lmin{A} - k_h2), -(k_h2 + gamma c)/2], [., lmin{Fv} - gamma e - k_h1]]`,
//!   `Q3D = 1/2 [[lmax{R}, gamma lmax{M}], [gamma lmax{M}, lmax{M}]]`.
//!   The radius r is the smallest on a log grid with k_sup(r) <= r (self-consistency), and
//!   gamma (free in (0, gamma_max)) is chosen to minimise k_sup.
//! - (94): `Delta h(t) = [M^(qd) - M(qd)] qd'' + [C^ - C](qd, qd') qd' + g^(qd) - g(qd)` for
//!   the nominal (^) and true arms, the true masses and inertias anywhere within the given
//!   fraction of the nominal ones (lengths, g and friction exact). Delta h is affine in
//!   (m1, m2, I1, I2), so its norm is largest at a vertex of that box: all 16 are tried at
//!   every sampled time. `lmax{M^-1} <= 1 / ((1 - fraction) lmin{M^})` because M is a sum
//!   of PSD matrices each linear in one of those parameters.
//! - (94) for serial chains ([`k_dh_chain`]): every link's mass and inertia tensor about its
//!   (fixed) centre of mass within the fraction; Delta h is linear in these 2n parameters and
//!   is bounded at each time by the triangle inequality over them (2^(2n) vertices would be
//!   too many for n = 6, 7); the M^-1 bound above holds as well (armature exact, PSD).

use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robot::chain::{ChainError, ChainParams, SerialChain};
use robot::model::{RobotModel, TwoLinkArm, TwoLinkParams};
use robot::trajectory::Trajectory;
use robot::{Matrix, Vector};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// A bad argument of a certificate entry point (or the chain it was asked about).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CertificateError {
    /// The end of the time range is negative, NaN or infinite.
    #[error("t_end = {t_end}: the end time of the trajectory range [0, t_end] must be finite and >= 0 s")]
    EndTime {
        /// The value given, s.
        t_end: f64,
    },
    /// The parameter-uncertainty fraction of (94)/(110) is outside [0, 1).
    #[error("fraction = {fraction}: the mass/inertia uncertainty fraction must be in [0, 1) (e.g. 0.1 for +-10 %)")]
    Fraction {
        /// The value given.
        fraction: f64,
    },
    /// The serial chain's parameters are invalid.
    #[error(transparent)]
    Chain(#[from] ChainError),
}

fn check_t_end(t_end: f64) -> Result<(), CertificateError> {
    if t_end.is_finite() && t_end >= 0.0 {
        Ok(())
    } else {
        Err(CertificateError::EndTime { t_end })
    }
}

fn check_fraction(fraction: f64) -> Result<(), CertificateError> {
    if (0.0..1.0).contains(&fraction) {
        Ok(())
    } else {
        Err(CertificateError::Fraction { fraction })
    }
}

/// How the robot constants are searched.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SamplingSettings {
    /// Random samples per constant.
    pub samples: usize,
    /// Seed of the ChaCha8 generator (same seed, same numbers).
    pub seed: u64,
    /// Best samples refined by the local pattern search.
    pub refine_starts: usize,
    /// Iterations of each pattern search.
    pub refine_iters: usize,
}

impl Default for SamplingSettings {
    fn default() -> Self {
        SamplingSettings {
            samples: 20_000,
            seed: 1,
            refine_starts: 8,
            refine_iters: 300,
        }
    }
}

/// Whether an estimate approximates a supremum or an infimum.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Extremum {
    /// Largest value found (a lower estimate of the supremum).
    Max,
    /// Smallest value found (an upper estimate of the infimum).
    Min,
}

/// A constant found by sampling plus local search: an estimate, not a proven bound.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// The extreme value found, in the constant's unit.
    pub value: f64,
    /// Supremum or infimum.
    pub extremum: Extremum,
    /// Random samples drawn.
    pub samples: usize,
    /// Further evaluations of the local search.
    pub refine_evaluations: usize,
    /// Where the extreme was found (the search variables, documented per constant).
    pub at: Vec<f64>,
}

/// Robot constants of (4), (10) and Theorem 1 for one model and trajectory (SI units).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotConstants {
    /// Number of joints n.
    pub n: usize,
    /// lambda_min{M(q)} over q, kg m^2 (at: q).
    pub lambda_min_m: Estimate,
    /// lambda_max{M(q)} over q, kg m^2 (at: q).
    pub lambda_max_m: Estimate,
    /// k_C1 of (4): sup ||C(q, x) y|| / (||x|| ||y||), kg m^2 (at: q, then unit x).
    pub k_c1: Estimate,
    /// ||qd'||_M = max over t in [0, T] of ||qd'(t)||, rad/s (at: t).
    pub qd_dot_max: Estimate,
    /// k_h1 of (10) = k_C1 ||qd'||_M, N m s/rad (derived from two estimates).
    pub k_h1: f64,
    /// k_h2 of (10) = sup ||h_p(t, q~)|| / ||tanh q~||, N m (at: t, then q~).
    pub k_h2: Estimate,
    /// lambda_min{Fv}, N m s/rad (exact: diagonal).
    pub lambda_min_fv: f64,
    /// lambda_max{Fv}, N m s/rad.
    pub lambda_max_fv: f64,
    /// Time range searched for the trajectory-dependent constants, s.
    pub t_span: [f64; 2],
}

/// Deterministic maximiser: `samples` random points from `sample`, the best `starts`
/// refined by a compass search within the box `[lo, hi]` (step halves on failure).
struct Search<'a> {
    lo: &'a [f64],
    hi: &'a [f64],
    settings: &'a SamplingSettings,
}

impl Search<'_> {
    fn maximise(
        &self,
        rng: &mut ChaCha8Rng,
        extremum: Extremum,
        mut sample: impl FnMut(&mut ChaCha8Rng) -> Vec<f64>,
        f: impl Fn(&[f64]) -> f64,
    ) -> Estimate {
        let sign = if extremum == Extremum::Max { 1.0 } else { -1.0 };
        let g = |x: &[f64]| {
            let v = sign * f(x);
            if v.is_nan() {
                f64::NEG_INFINITY
            } else {
                v
            }
        };
        let s = self.settings;
        let mut pool: Vec<(f64, Vec<f64>)> = Vec::with_capacity(s.samples);
        for _ in 0..s.samples.max(1) {
            let x = sample(rng);
            pool.push((g(&x), x));
        }
        pool.sort_by(|a, b| b.0.total_cmp(&a.0));
        pool.truncate(s.refine_starts.max(1));
        let mut evals = 0;
        let mut best = pool[0].clone();
        for (v0, x0) in pool {
            let (mut v, mut x) = (v0, x0);
            let mut step: Vec<f64> = self
                .lo
                .iter()
                .zip(self.hi)
                .map(|(l, h)| (h - l) / 20.0)
                .collect();
            for _ in 0..s.refine_iters {
                let mut improved = false;
                for d in 0..x.len() {
                    for dir in [1.0, -1.0] {
                        let mut y = x.clone();
                        y[d] = (y[d] + dir * step[d]).clamp(self.lo[d], self.hi[d]);
                        let vy = g(&y);
                        evals += 1;
                        if vy > v {
                            v = vy;
                            x = y;
                            improved = true;
                        }
                    }
                }
                if !improved {
                    step.iter_mut().for_each(|s| *s *= 0.5);
                    if step
                        .iter()
                        .zip(self.lo.iter().zip(self.hi))
                        .all(|(s, (l, h))| *s < 1e-12 * (h - l))
                    {
                        break;
                    }
                }
            }
            if v > best.0 {
                best = (v, x);
            }
        }
        Estimate {
            value: sign * best.0,
            extremum,
            samples: s.samples.max(1),
            refine_evaluations: evals,
            at: best.1,
        }
    }
}

fn to_dmatrix<const N: usize>(m: &Matrix<N>) -> DMatrix<f64> {
    DMatrix::from_column_slice(N, N, m.as_slice())
}

/// Iterations nalgebra's eigenvalue and SVD solvers may take (its default, 0, is "until
/// convergence", which never comes for a matrix of infinities or NaNs: `check` then hung).
const SOLVER_ITERATIONS: usize = 10_000;

/// (lambda_min, lambda_max) of a symmetric matrix; (-inf, +inf) for a matrix that is not
/// finite (an arm whose parameters overflow) or on which the solver does not converge, so
/// that the bounds it feeds are unbounded and nothing is certified.
fn sym_extremes<const N: usize>(m: &Matrix<N>) -> (f64, f64) {
    let unbounded = (f64::NEG_INFINITY, f64::INFINITY);
    if !m.iter().all(|x| x.is_finite()) {
        return unbounded;
    }
    match nalgebra::SymmetricEigen::try_new(to_dmatrix(m), f64::EPSILON, SOLVER_ITERATIONS) {
        Some(e) => (e.eigenvalues.min(), e.eigenvalues.max()),
        None => unbounded,
    }
}

/// Largest singular value; +inf for a matrix that is not finite or on which the solver does
/// not converge (see [`sym_extremes`]).
fn sigma_max<const N: usize>(m: &Matrix<N>) -> f64 {
    if !m.iter().all(|x| x.is_finite()) {
        return f64::INFINITY;
    }
    match nalgebra::SVD::try_new(to_dmatrix(m), false, false, f64::EPSILON, SOLVER_ITERATIONS) {
        Some(svd) => svd.singular_values.max(),
        None => f64::INFINITY,
    }
}

fn vec_of<const N: usize>(x: &[f64]) -> Vector<N> {
    Vector::<N>::from_fn(|i, _| x[i])
}

fn tanh_norm<const N: usize>(x: &Vector<N>) -> f64 {
    x.map(f64::tanh).norm()
}

/// `h_p(t, q~)` of the split of (7) (see the module notes), N m.
pub fn h_position_part<const N: usize>(
    model: &dyn RobotModel<N>,
    traj: &dyn Trajectory<N>,
    t: f64,
    e: &Vector<N>,
) -> Vector<N> {
    let p = traj.eval(t);
    let q = p.q - e;
    (model.mass_matrix(&p.q) - model.mass_matrix(&q)) * p.qdd
        + (model.coriolis_matrix(&p.q, &p.qd) - model.coriolis_matrix(&q, &p.qd)) * p.qd
        + model.gravity(&p.q)
        - model.gravity(&q)
}

/// `h(q~, q~')` of (7) at time t, N m: `[M(qd) - M(q)] qd'' + g(qd) - g(q) + [C(qd, qd') -
/// C(q, q')] qd'` with q = qd - q~, q' = qd' - q~'.
pub fn h_full<const N: usize>(
    model: &dyn RobotModel<N>,
    traj: &dyn Trajectory<N>,
    t: f64,
    e: &Vector<N>,
    ed: &Vector<N>,
) -> Vector<N> {
    let p = traj.eval(t);
    let q = p.q - e;
    let qv = p.qd - ed;
    (model.mass_matrix(&p.q) - model.mass_matrix(&q)) * p.qdd + model.gravity(&p.q)
        - model.gravity(&q)
        + (model.coriolis_matrix(&p.q, &p.qd) - model.coriolis_matrix(&q, &qv)) * p.qd
}

/// Estimates the robot constants of `model` along `traj` over t in [0, t_end] (s).
///
/// # Errors
/// [`CertificateError::EndTime`] unless `t_end` is finite and >= 0.
pub fn robot_constants<const N: usize>(
    model: &dyn RobotModel<N>,
    traj: &dyn Trajectory<N>,
    t_end: f64,
    settings: &SamplingSettings,
) -> Result<RobotConstants, CertificateError> {
    check_t_end(t_end)?;
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
    let box_q = (vec![-PI; N], vec![PI; N]);
    let uniform = |lo: &[f64], hi: &[f64], rng: &mut ChaCha8Rng| -> Vec<f64> {
        lo.iter()
            .zip(hi)
            .map(|(l, h)| rng.gen_range(*l..=*h))
            .collect()
    };
    let search = Search {
        lo: &box_q.0,
        hi: &box_q.1,
        settings,
    };
    let lambda_min_m = search.maximise(
        &mut rng,
        Extremum::Min,
        |r| uniform(&box_q.0, &box_q.1, r),
        |x| sym_extremes(&model.mass_matrix(&vec_of::<N>(x))).0,
    );
    let lambda_max_m = search.maximise(
        &mut rng,
        Extremum::Max,
        |r| uniform(&box_q.0, &box_q.1, r),
        |x| sym_extremes(&model.mass_matrix(&vec_of::<N>(x))).1,
    );
    // k_C1: variables (q, x) with x normalised inside the objective; C is linear in x.
    let lo_c: Vec<f64> = [vec![-PI; N], vec![-1.0; N]].concat();
    let hi_c: Vec<f64> = [vec![PI; N], vec![1.0; N]].concat();
    let search_c = Search {
        lo: &lo_c,
        hi: &hi_c,
        settings,
    };
    let mut k_c1 = search_c.maximise(
        &mut rng,
        Extremum::Max,
        |r| uniform(&lo_c, &hi_c, r),
        |x| {
            let q = vec_of::<N>(&x[..N]);
            let v = vec_of::<N>(&x[N..]);
            let n = v.norm();
            if n < 1e-9 {
                return 0.0;
            }
            sigma_max(&model.coriolis_matrix(&q, &(v / n)))
        },
    );
    let nv = Vector::<N>::from_fn(|i, _| k_c1.at[N + i]).norm();
    k_c1.at[N..].iter_mut().for_each(|x| *x /= nv);
    let (lo_t, hi_t) = (vec![0.0], vec![t_end]);
    let search_t = Search {
        lo: &lo_t,
        hi: &hi_t,
        settings,
    };
    let qd_dot_max = search_t.maximise(
        &mut rng,
        Extremum::Max,
        |r| vec![r.gen_range(0.0..=t_end)],
        |x| traj.eval(x[0]).qd.norm(),
    );
    // k_h2: variables (t, q~); half the samples concentrate near q~ = 0 (log radius), where
    // the ratio is a 0/0 limit.
    let lo_h: Vec<f64> = [vec![0.0], vec![-PI; N]].concat();
    let hi_h: Vec<f64> = [vec![t_end], vec![PI; N]].concat();
    let search_h = Search {
        lo: &lo_h,
        hi: &hi_h,
        settings,
    };
    let k_h2 = search_h.maximise(
        &mut rng,
        Extremum::Max,
        |r| {
            let t = r.gen_range(0.0..=t_end);
            let e: Vec<f64> = if r.gen_bool(0.5) {
                (0..N).map(|_| r.gen_range(-PI..=PI)).collect()
            } else {
                let d: Vec<f64> = (0..N).map(|_| r.gen_range(-1.0..=1.0)).collect();
                let n = d.iter().map(|x| x * x).sum::<f64>().sqrt().max(1e-12);
                let rad = 10f64.powf(r.gen_range(-3.0..=PI.log10()));
                d.iter().map(|x| x / n * rad).collect()
            };
            [vec![t], e].concat()
        },
        |x| {
            let e = vec_of::<N>(&x[1..]);
            let d = tanh_norm(&e);
            if d < 1e-12 {
                return 0.0;
            }
            h_position_part(model, traj, x[0], &e).norm() / d
        },
    );
    let fv = model.viscous();
    Ok(RobotConstants {
        n: N,
        k_h1: k_c1.value * qd_dot_max.value,
        lambda_min_m,
        lambda_max_m,
        k_c1,
        qd_dot_max,
        k_h2,
        lambda_min_fv: fv.min(),
        lambda_max_fv: fv.max(),
        t_span: [0.0, t_end],
    })
}

/// Per-arm SFC constants of docs/sfc.md §4 in SI units (docs/stability.md §5 Decision), over the joints:
/// lmin{A} = min alpha_i, lmin{B} = min beta_i, lmax{Z} = max zeta_i, lmax{R} = max rho_i.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SfcConstants {
    /// lambda_min{A}, N m (Lemma 3).
    pub lambda_min_a: f64,
    /// lambda_min{B}, N m (Lemma 2).
    pub lambda_min_b: f64,
    /// lambda_max{Z}, N m s/rad (P3).
    pub lambda_max_z: f64,
    /// lambda_max{R}, N m/rad (P3); needed only by the sensitivity bound (Q3D).
    pub lambda_max_r: Option<f64>,
}

/// One inequality `lhs > rhs` of Theorem 1 at the chosen gamma.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConditionMargin {
    /// "(70)", "(71)" or "(72)".
    pub condition: String,
    /// What the left side is, e.g. "lambda_min(Fv)".
    pub quantity: String,
    /// Left side (the premise's available value).
    pub lhs: f64,
    /// Right side (what it needs to exceed); None when undefined ((70) while (71) fails).
    pub rhs: Option<f64>,
    /// lhs - rhs (positive = holds), in the condition's unit; None when rhs is undefined.
    pub margin: Option<f64>,
    /// Whether `lhs > rhs`.
    pub holds: bool,
}

/// Verdict of Theorem 1 (70)-(72) with the gamma that maximises the worst relative margin.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TheoremReport {
    /// Upper end of (72): sqrt(lmin{M} lmin{B}) / lmax{M} (NaN if lmin{B} <= 0).
    pub gamma_max: f64,
    /// The chosen gamma in (0, gamma_max), or None if the interval is empty.
    pub gamma: Option<f64>,
    /// c = lmax{Z} + lmax{Fv} + k_h1 + k_C1 ||qd'||_M.
    pub c: f64,
    /// e = sqrt(n) k_C1 + lmax{M}.
    pub e: f64,
    /// (72), (71), (70) at gamma.
    pub conditions: Vec<ConditionMargin>,
    /// All three hold for gamma (with the robot constants being estimates).
    pub certified: bool,
    /// One sentence per failing premise, with the numbers.
    pub failures: Vec<String>,
}

fn rel(lhs: f64, rhs: f64) -> f64 {
    if rhs.is_infinite() {
        return -1.0;
    }
    let s = lhs.abs().max(rhs.abs()).max(1e-300);
    (lhs - rhs) / s
}

struct Theorem<'a> {
    r: &'a RobotConstants,
    s: &'a SfcConstants,
    c: f64,
    e: f64,
}

impl Theorem<'_> {
    fn rhs71(&self, g: f64) -> f64 {
        g * self.e + self.r.k_h1
    }
    fn rhs70(&self, g: f64) -> f64 {
        let d = self.r.lambda_min_fv - self.rhs71(g);
        if d <= 0.0 {
            return f64::INFINITY;
        }
        let k2 = self.r.k_h2.value;
        k2 + (k2 + g * self.c).powi(2) / (4.0 * g * d)
    }
    /// Objective of the gamma search: the worse relative margin; while (71) fails (70) is
    /// undefined, and the objective (below -1) then only rewards (71)'s margin.
    fn worst(&self, g: f64) -> f64 {
        let m71 = rel(self.r.lambda_min_fv, self.rhs71(g));
        let r70 = self.rhs70(g);
        if r70.is_infinite() {
            return -2.0 + m71;
        }
        m71.min(rel(self.s.lambda_min_a, r70))
    }
}

/// Checks Theorem 1 for the robot constants and the SFC constants; searches gamma on a
/// log grid of (0, gamma_max) refined by golden sections to maximise the worse relative
/// margin of (70) and (71).
pub fn theorem1(robot: &RobotConstants, sfc: &SfcConstants) -> TheoremReport {
    let n = robot.n as f64;
    let lmin_m = robot.lambda_min_m.value;
    let lmax_m = robot.lambda_max_m.value;
    let c = sfc.lambda_max_z
        + robot.lambda_max_fv
        + robot.k_h1
        + robot.k_c1.value * robot.qd_dot_max.value;
    let e = n.sqrt() * robot.k_c1.value + lmax_m;
    let th = Theorem {
        r: robot,
        s: sfc,
        c,
        e,
    };
    let gamma_max = if sfc.lambda_min_b > 0.0 && lmin_m > 0.0 {
        (lmin_m * sfc.lambda_min_b).sqrt() / lmax_m
    } else {
        f64::NAN
    };
    let mut failures = Vec::new();
    if gamma_max.is_nan() || gamma_max <= 0.0 {
        failures.push(format!(
            "(72) needs lambda_min(B) > 0 (and lambda_min(M) > 0); the SFCs have lambda_min(B) = {} N m",
            sfc.lambda_min_b
        ));
        return TheoremReport {
            gamma_max,
            gamma: None,
            c,
            e,
            conditions: Vec::new(),
            certified: false,
            failures,
        };
    }
    // Log grid over (0, gamma_max), then golden-section refinement around the best point.
    let m = 4000;
    let grid = |i: usize| gamma_max * 10f64.powf(-9.0 + 9.0 * i as f64 / m as f64) * (1.0 - 1e-9);
    let best_i = (0..=m)
        .max_by(|&a, &b| th.worst(grid(a)).total_cmp(&th.worst(grid(b))))
        .unwrap_or(m);
    let (mut a, mut b) = (grid(best_i.saturating_sub(1)), grid((best_i + 1).min(m)));
    let phi = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..100 {
        let x1 = b - phi * (b - a);
        let x2 = a + phi * (b - a);
        if th.worst(x1) >= th.worst(x2) {
            b = x2;
        } else {
            a = x1;
        }
    }
    let mut g = 0.5 * (a + b);
    if th.worst(grid(best_i)) > th.worst(g) {
        g = grid(best_i);
    }
    let r71 = th.rhs71(g);
    let r70 = th.rhs70(g);
    let cond = |name: &str, q: &str, lhs: f64, rhs: f64| ConditionMargin {
        condition: name.into(),
        quantity: q.into(),
        lhs,
        rhs: rhs.is_finite().then_some(rhs),
        margin: rhs.is_finite().then_some(lhs - rhs),
        holds: lhs > rhs,
    };
    let conditions = vec![
        cond(
            "(72)",
            "gamma_max = sqrt(lmin(M) lmin(B)) / lmax(M)",
            gamma_max,
            g,
        ),
        cond("(71)", "lambda_min(Fv)", robot.lambda_min_fv, r71),
        cond("(70)", "lambda_min(A)", sfc.lambda_min_a, r70),
    ];
    if robot.lambda_min_fv <= r71 {
        failures.push(format!(
            "(71) needs lambda_min(Fv) > {r71:.4} N m s/rad at gamma = {g:.4e} (> k_h1 = {:.4} for any \
             gamma), the arm has {:.4}",
            robot.k_h1, robot.lambda_min_fv
        ));
    }
    if sfc.lambda_min_a <= r70 {
        if r70.is_infinite() {
            let k2 = robot.k_h2.value;
            let mut msg =
                "(70) cannot hold while (71) fails: its right side is unbounded".to_string();
            if sfc.lambda_min_a <= k2 {
                msg += &format!(
                    "; in any case it needs lambda_min(A) > k_h2 = {k2:.4} N m for every gamma, the \
                     SFCs have {:.4}",
                    sfc.lambda_min_a
                );
            }
            failures.push(msg);
        } else {
            failures.push(format!(
                "(70) needs lambda_min(A) > {r70:.4} N m at gamma = {g:.4e}, the SFCs have {:.4}",
                sfc.lambda_min_a
            ));
        }
    }
    let certified = conditions.iter().all(|c| c.holds);
    TheoremReport {
        gamma_max,
        gamma: Some(g),
        c,
        e,
        conditions,
        certified,
        failures,
    }
}

/// Sensitivity bound (110) with its ingredients; `k_sup` is None when no self-consistent
/// radius exists (e.g. Theorem 1 fails), with the reason in `note`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensitivityReport {
    /// Fractional bound on the deviation of masses and inertias (e.g. 0.1 = +-10 %).
    pub fraction: f64,
    /// k_Dh of (94), N m.
    pub k_dh: Estimate,
    /// Bound on lambda_max{M^-1} of the true arm, 1/(kg m^2).
    pub lambda_max_m_inv: f64,
    /// gamma used (chosen in (0, gamma_max) to minimise k_sup).
    pub gamma: Option<f64>,
    /// Radius r of the ball (self-consistent: k_sup(r) <= r).
    pub radius: Option<f64>,
    /// eps = tanh(r)/r.
    pub epsilon: Option<f64>,
    /// lambda_min{Q1D}, lambda_min{Q2D}, lambda_max{Q3D} at r.
    pub q_extremes: Option<[f64; 3]>,
    /// Ultimate bound on ||[q~, q~']|| (rad, rad/s), (110).
    pub k_sup: Option<f64>,
    /// Why k_sup is missing, or caveats.
    pub note: String,
    /// Assumptions made (see the module documentation).
    pub assumptions: Vec<String>,
}

/// k_Dh of (94) for the two-link arm: sup over t in [0, t_end] and over the true arms whose
/// m1, m2, I1, I2 deviate by at most `fraction` from `nominal` of `||Delta h(t)||` (N m).
/// At: t.
///
/// # Errors
/// [`CertificateError::EndTime`] unless `t_end` is finite and >= 0,
/// [`CertificateError::Fraction`] unless `fraction` is in [0, 1).
pub fn k_dh_two_link(
    nominal: &TwoLinkParams,
    traj: &dyn Trajectory<2>,
    t_end: f64,
    fraction: f64,
    settings: &SamplingSettings,
) -> Result<Estimate, CertificateError> {
    check_t_end(t_end)?;
    check_fraction(fraction)?;
    let nom = TwoLinkArm::new(nominal.clone());
    let vertices: Vec<TwoLinkArm> = (0..16)
        .map(|v: u32| {
            let f = |bit: u32| {
                if v & (1 << bit) != 0 {
                    1.0 + fraction
                } else {
                    1.0 - fraction
                }
            };
            let mut p = nominal.clone();
            p.m1 *= f(0);
            p.m2 *= f(1);
            p.i1 *= f(2);
            p.i2 *= f(3);
            TwoLinkArm::new(p)
        })
        .collect();
    let dh = |t: f64| {
        let p = traj.eval(t);
        let f0 =
            nom.mass_matrix(&p.q) * p.qdd + nom.coriolis_times_qd(&p.q, &p.qd) + nom.gravity(&p.q);
        vertices
            .iter()
            .map(|a| {
                (f0 - a.mass_matrix(&p.q) * p.qdd
                    - a.coriolis_times_qd(&p.q, &p.qd)
                    - a.gravity(&p.q))
                .norm()
            })
            .fold(0.0, f64::max)
    };
    Ok(sup_over_time(t_end, settings, dh))
}

/// The sup of `dh` over t in [0, t_end] (sampling plus local search), as the k_Dh of (94).
fn sup_over_time(t_end: f64, settings: &SamplingSettings, dh: impl Fn(f64) -> f64) -> Estimate {
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed ^ 0x94);
    let (lo, hi) = (vec![0.0], vec![t_end]);
    Search {
        lo: &lo,
        hi: &hi,
        settings,
    }
    .maximise(
        &mut rng,
        Extremum::Max,
        |r| vec![r.gen_range(0.0..=t_end)],
        |x| dh(x[0]),
    )
}

fn sym2_min_max(a: f64, b: f64, d: f64) -> (f64, f64) {
    let m = 0.5 * (a + d);
    let r = (0.25 * (a - d).powi(2) + b * b).sqrt();
    (m - r, m + r)
}

/// The sensitivity bound (110) given Theorem 1's gamma, the constants and k_Dh.
///
/// # Errors
/// [`CertificateError::Fraction`] unless `fraction` is in [0, 1) (at 1 the bound on
/// lmax{M^-1} is infinite, beyond it negative).
pub fn sensitivity(
    robot: &RobotConstants,
    sfc: &SfcConstants,
    theorem: &TheoremReport,
    fraction: f64,
    k_dh: Estimate,
) -> Result<SensitivityReport, CertificateError> {
    check_fraction(fraction)?;
    let assumptions = vec![
        "Q1D, Q2D, Q3D reconstructed from the Lyapunov function of Theorem 1 in w = [||q~||, ||q~'||] \
         with eps = tanh(r)/r (docs/stability.md §5.6)"
            .to_string(),
        "Delta h of (94): feedforward mismatch along the desired trajectory, masses and inertias \
         within the fraction, lengths/g/friction exact; worst vertex of the parameter box"
            .to_string(),
        "lmax{M^-1} <= 1 / ((1 - fraction) lmin{M nominal})".to_string(),
        "gamma on a log grid of (0, gamma_max) and r the smallest radius on a log grid of \
         [1e-4, 1e2] with k_sup(r) <= r; the pair with the smallest k_sup is reported"
            .to_string(),
    ];
    let lmin_m = robot.lambda_min_m.value;
    let lmax_m = robot.lambda_max_m.value;
    let lmax_minv = 1.0 / ((1.0 - fraction) * lmin_m);
    let mut out = SensitivityReport {
        fraction,
        k_dh,
        lambda_max_m_inv: lmax_minv,
        gamma: theorem.gamma,
        radius: None,
        epsilon: None,
        q_extremes: None,
        k_sup: None,
        note: String::new(),
        assumptions,
    };
    let (Some(_), Some(lmax_r)) = (theorem.gamma, sfc.lambda_max_r) else {
        out.note = if theorem.gamma.is_none() {
            "no gamma satisfies (72)".into()
        } else {
            "lambda_max(R) (rho) not given".into()
        };
        return Ok(out);
    };
    let k2 = robot.k_h2.value;
    let kdh = out.k_dh.value;
    let ksup_at = |g: f64, r: f64| -> Option<(f64, f64, [f64; 3])> {
        let m71 = robot.lambda_min_fv - g * theorem.e - robot.k_h1;
        let eps = r.tanh() / r;
        let q1 = sym2_min_max(
            0.5 * eps * eps * sfc.lambda_min_b,
            -0.5 * g * lmax_m,
            0.5 * lmin_m,
        );
        let q2 = sym2_min_max(
            eps * eps * g * (sfc.lambda_min_a - k2),
            -0.5 * (k2 + g * theorem.c),
            m71,
        );
        let q3 = sym2_min_max(0.5 * lmax_r, 0.5 * g * lmax_m, 0.5 * lmax_m);
        if !(q1.0 > 0.0 && q2.0 > 0.0) {
            return None;
        }
        let k = 2f64.sqrt() * lmax_minv * kdh * g.max(1.0) / (g * q2.0) * (q3.1 / q1.0).sqrt();
        Some((k, eps, [q1.0, q2.0, q3.1]))
    };
    // gamma on a log grid of (0, gamma_max); for each, the smallest self-consistent radius;
    // keep the gamma giving the smallest bound.
    let mut best: Option<(f64, f64, f64, f64, [f64; 3])> = None;
    let mut best_unconsistent: Option<f64> = None;
    for j in 0..=200 {
        let g = theorem.gamma_max * 10f64.powf(-6.0 + 6.0 * f64::from(j) / 200.0) * (1.0 - 1e-9);
        for i in 0..=600 {
            let r = 10f64.powf(-4.0 + 6.0 * f64::from(i) / 600.0);
            if let Some((k, eps, q)) = ksup_at(g, r) {
                if k <= r {
                    if best.is_none_or(|b| k < b.0) {
                        best = Some((k, g, r, eps, q));
                    }
                    break;
                }
                best_unconsistent = Some(best_unconsistent.map_or(k, |b: f64| b.min(k)));
            }
        }
    }
    if let Some((k, g, r, eps, q)) = best {
        out.gamma = Some(g);
        out.radius = Some(r);
        out.epsilon = Some(eps);
        out.q_extremes = Some(q);
        out.k_sup = Some(k);
        out.note = "ultimate bound valid for initial errors inside the ball of radius r; gamma \
                    chosen to minimise k_sup"
            .into();
        return Ok(out);
    }
    out.note = match best_unconsistent {
        None => "Q1D or Q2D is not positive definite for any radius (Theorem 1 fails)".into(),
        Some(k) => format!("no radius r with k_sup(r) <= r; smallest k_sup found {k:.4}"),
    };
    Ok(out)
}

impl SfcConstants {
    /// Aggregates per-joint constants (SI): lmin{A} = min alpha_i, lmin{B} = min beta_i,
    /// lmax{Z} = max zeta_i, lmax{R} = max rho_i (None if `rho` is empty).
    pub fn from_joints(alpha: &[f64], beta: &[f64], zeta: &[f64], rho: &[f64]) -> Self {
        let min = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
        let max = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        SfcConstants {
            lambda_min_a: min(alpha),
            lambda_min_b: min(beta),
            lambda_max_z: max(zeta),
            lambda_max_r: (!rho.is_empty()).then(|| max(rho)),
        }
    }
}

/// Robot constants, Theorem 1 and (optionally) the sensitivity bound, in one serialisable
/// report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CertificateReport {
    /// Estimated robot constants (of the nominal model; Coulomb friction is a disturbance
    /// outside the theorem).
    pub robot: RobotConstants,
    /// The SFC constants the verdict used.
    pub sfc: SfcConstants,
    /// Theorem 1 verdict and margins.
    pub theorem: TheoremReport,
    /// (110) for the given parameter uncertainty, if one was given.
    pub sensitivity: Option<SensitivityReport>,
    /// The sampling settings (reproduce the numbers with them).
    pub settings: SamplingSettings,
}

/// The full certificate of the two-link arm with nominal parameters `nominal` along `traj`
/// over [0, t_end] s; `uncertainty` is the fractional bound on masses and inertias for (110).
///
/// # Errors
/// [`CertificateError::EndTime`] unless `t_end` is finite and >= 0,
/// [`CertificateError::Fraction`] unless `uncertainty` is None or in [0, 1).
pub fn certify_two_link(
    nominal: &TwoLinkParams,
    traj: &dyn Trajectory<2>,
    t_end: f64,
    sfc: &SfcConstants,
    uncertainty: Option<f64>,
    settings: &SamplingSettings,
) -> Result<CertificateReport, CertificateError> {
    let arm = TwoLinkArm::new(nominal.clone());
    certificate(&arm, traj, t_end, sfc, uncertainty, settings, |f| {
        k_dh_two_link(nominal, traj, t_end, f, settings)
    })
}

/// Robot constants of `arm`, Theorem 1, and with `uncertainty` (110) with `k_dh(fraction)`.
fn certificate<const N: usize>(
    arm: &dyn RobotModel<N>,
    traj: &dyn Trajectory<N>,
    t_end: f64,
    sfc: &SfcConstants,
    uncertainty: Option<f64>,
    settings: &SamplingSettings,
    k_dh: impl FnOnce(f64) -> Result<Estimate, CertificateError>,
) -> Result<CertificateReport, CertificateError> {
    let robot = robot_constants(arm, traj, t_end, settings)?;
    let theorem = theorem1(&robot, sfc);
    let sensitivity = match uncertainty {
        None => None,
        Some(f) => {
            let k_dh = k_dh(f)?;
            Some(sensitivity(&robot, sfc, &theorem, f, k_dh)?)
        }
    };
    Ok(CertificateReport {
        robot,
        sfc: sfc.clone(),
        theorem,
        sensitivity,
        settings: settings.clone(),
    })
}

/// The 2n unit directions of (94) for a serial chain: for every link, the chain with that
/// link's mass doubled (centre of mass kept) and the chain with its inertia tensor about the
/// centre of mass doubled. The inverse dynamics is linear in each link's spatial inertia,
/// which is linear in (mass, COM inertia) for a fixed centre of mass, so
/// `h(true) - h(nominal) = sum_k delta_k (h(direction k) - h(nominal))` with
/// `|delta_k| <= fraction`.
fn chain_directions<const N: usize>(
    nominal: &ChainParams,
) -> Result<(SerialChain<N>, Vec<SerialChain<N>>), ChainError> {
    let nom = SerialChain::<N>::new(nominal.clone())?;
    let mut dirs = Vec::with_capacity(2 * N);
    for i in 0..N {
        let mut pm = nominal.clone();
        pm.links[i].mass_kg *= 2.0;
        dirs.push(SerialChain::<N>::new(pm)?);
        let mut pi = nominal.clone();
        pi.links[i].inertia_kg_m2.iter_mut().for_each(|x| *x *= 2.0);
        dirs.push(SerialChain::<N>::new(pi)?);
    }
    Ok((nom, dirs))
}

/// k_Dh of (94) for a serial chain whose link masses and inertia tensors (about fixed centres
/// of mass) deviate by at most `fraction` from `nominal` (geometry, armature, gravity and
/// friction exact), N m. At every time the triangle inequality over the 2n parameter
/// directions, `||Delta h(t)|| <= fraction * sum_k ||h_k(t) - h(t)||` (see
/// `chain_directions`), gives an upper bound of the sup over the parameter box (exact when
/// the directions are aligned; the 2^(2n) vertices are not enumerated); the sup over t in
/// [0, t_end] is, as everywhere here, an estimate by sampling plus local search. At: t.
///
/// # Errors
/// [`CertificateError::EndTime`], [`CertificateError::Fraction`] as [`k_dh_two_link`];
/// [`CertificateError::Chain`] if `nominal` is not a valid chain.
pub fn k_dh_chain<const N: usize>(
    nominal: &ChainParams,
    traj: &dyn Trajectory<N>,
    t_end: f64,
    fraction: f64,
    settings: &SamplingSettings,
) -> Result<Estimate, CertificateError> {
    check_t_end(t_end)?;
    check_fraction(fraction)?;
    let (nom, dirs) = chain_directions::<N>(nominal)?;
    let dh = |t: f64| {
        let p = traj.eval(t);
        let h0 = nom.rnea(&p.q, &p.qd, &p.qdd, true);
        fraction
            * dirs
                .iter()
                .map(|a| (a.rnea(&p.q, &p.qd, &p.qdd, true) - h0).norm())
                .sum::<f64>()
    };
    Ok(sup_over_time(t_end, settings, dh))
}

/// The full certificate of a serial chain with nominal parameters `nominal` along `traj`
/// over [0, t_end] s (robot constants, Theorem 1, and (110) with [`k_dh_chain`] when
/// `uncertainty` is given).
///
/// # Errors
/// As [`certify_two_link`], and [`CertificateError::Chain`] if `nominal` is not a valid chain.
pub fn certify_chain<const N: usize>(
    nominal: &ChainParams,
    traj: &dyn Trajectory<N>,
    t_end: f64,
    sfc: &SfcConstants,
    uncertainty: Option<f64>,
    settings: &SamplingSettings,
) -> Result<CertificateReport, CertificateError> {
    let arm = SerialChain::<N>::new(nominal.clone())?;
    let mut report = certificate(&arm, traj, t_end, sfc, uncertainty, settings, |f| {
        k_dh_chain(nominal, traj, t_end, f, settings)
    })?;
    if let Some(a) = report
        .sensitivity
        .as_mut()
        .and_then(|s| s.assumptions.get_mut(1))
    {
        *a = "Delta h of (94): feedforward mismatch along the desired trajectory, every \
              link's mass and COM inertia tensor within the fraction (centres of mass, \
              geometry, armature, g and friction exact); bounded at each time by the \
              triangle inequality over the 2n parameter directions (Delta h is linear \
              in them), an upper bound of the worst vertex"
            .to_string();
    }
    Ok(report)
}

/// The nominal arm a certificate is computed for (the controller model of a scenario).
#[derive(Clone, Copy, Debug)]
pub enum NominalArm<'a> {
    /// The two-link arm of docs/control-laws.md §3 with these parameters; needs a 2-joint trajectory.
    TwoLink(&'a TwoLinkParams),
    /// A serial chain with these parameters.
    Chain(&'a ChainParams),
}

/// Why [`certify`] produced no certificate.
#[derive(Debug, thiserror::Error)]
pub enum CertifyError {
    /// The nominal chain is not a valid chain of the trajectory's joint count.
    #[error(transparent)]
    Chain(#[from] ChainError),
    /// The certificate's arguments are out of range (end time, uncertainty fraction).
    #[error(transparent)]
    Certificate(#[from] CertificateError),
    /// A two-link nominal arm with a trajectory of another joint count.
    #[error("a two-link nominal arm needs a 2-joint trajectory, this one has {joints} joints")]
    TwoLinkJoints {
        /// Joints of the trajectory.
        joints: usize,
    },
}

/// A trajectory of `N = 2` joints seen as a `Trajectory<2>`.
struct TwoJoints<'a, const N: usize>(&'a dyn Trajectory<N>);

impl<const N: usize> Trajectory<2> for TwoJoints<'_, N> {
    fn eval(&self, t: f64) -> robot::TrajPoint<2> {
        let p = self.0.eval(t);
        robot::TrajPoint {
            q: Vector::<2>::from_column_slice(p.q.as_slice()),
            qd: Vector::<2>::from_column_slice(p.qd.as_slice()),
            qdd: Vector::<2>::from_column_slice(p.qdd.as_slice()),
        }
    }
}

/// The full certificate of the nominal arm `nominal` along the `N`-joint trajectory `traj`
/// over [0, t_end] s: [`certify_two_link`] or [`certify_chain`] as the arm requires, with
/// the SFC constants `sfc`, the fractional mass/inertia bound `uncertainty` for (110) and
/// the search `settings`.
pub fn certify<const N: usize>(
    nominal: NominalArm<'_>,
    traj: &dyn Trajectory<N>,
    t_end: f64,
    sfc: &SfcConstants,
    uncertainty: Option<f64>,
    settings: &SamplingSettings,
) -> Result<CertificateReport, CertifyError> {
    match nominal {
        NominalArm::TwoLink(params) if N == 2 => Ok(certify_two_link(
            params,
            &TwoJoints(traj),
            t_end,
            sfc,
            uncertainty,
            settings,
        )?),
        NominalArm::TwoLink(_) => Err(CertifyError::TwoLinkJoints { joints: N }),
        NominalArm::Chain(params) => Ok(certify_chain::<N>(
            params,
            traj,
            t_end,
            sfc,
            uncertainty,
            settings,
        )?),
    }
}
