//! K-lane forward dynamics of a serial chain in SIMD registers, for the lockstep simulation
//! of several candidates on one chain scenario (docs/simulation.md §7.9).
//!
//! [`SerialChain::forward_dynamics_v`] is [`crate::RobotModel::forward_dynamics`] of the
//! chain (`forward.rs`: the link transforms once, RNEA bias `C q' + g`, the friction (2),
//! CRBA `M`, Cholesky solve) for K states at once, lane l = state l. Every lane performs the
//! scalar code's operations in the same order, nalgebra's included (matrix-vector products
//! column by column, dot products of fixed 3-vectors as `(a + b) + c`, the dynamic-size dot
//! products of the Cholesky back substitution from `0 +`, the Cholesky factor column by
//! column), with [`crate::fastmath::sin_cos_v`] (the lane form of the scalar `sin_cos`), so each lane is bitwise the
//! scalar result (tested in `sim`'s lockstep tests). A lane whose M(q) is not positive
//! definite gets NaN, as the scalar code returns.
//!
//! Everything here is `#[inline(always)]` and free of closures: call it from a function
//! compiled with the token's instruction set (`#[target_feature]`), as the `*_avx2` and
//! `*_avx512` entries below do; they are not inlined into their callers, so each chain size
//! compiles once per instruction set however many loops use it.

#![allow(clippy::needless_range_loop)] // index loops: no closures under target_feature

use super::frames::{BodyInertia, JointConst, Planar};
use super::{LinkConst, SerialChain};
use crate::fastmath::sin_cos_v;
use lanes::{Isa, Mask, Vf64};
use nalgebra::{Matrix3, Vector3};

/// A 3-vector of K lanes per component.
type V3<V> = [V; 3];
/// A 3x3 matrix of K lanes per entry, `m[row][column]`.
type M3<V> = [[V; 3]; 3];

/// [`Planar`] in lanes: the joint rotation's cos, sin and the double angle's.
#[derive(Clone, Copy)]
struct PlanarV<V> {
    c: V,
    s: V,
    c2: V,
    s2: V,
}

/// `Planar::new(s, c)` lane-wise.
#[inline(always)]
fn planar<T: Isa<K>, const K: usize>(v: T, s: T::V, c: T::V) -> PlanarV<T::V> {
    PlanarV {
        c,
        s,
        c2: c.mul(c).sub(s.mul(s)),
        s2: v.splat(2.0).mul(c).mul(s),
    }
}

#[inline(always)]
fn splat3<T: Isa<K>, const K: usize>(v: T, x: &Vector3<f64>) -> V3<T::V> {
    [v.splat(x.x), v.splat(x.y), v.splat(x.z)]
}

#[inline(always)]
fn splat33<T: Isa<K>, const K: usize>(v: T, m: &Matrix3<f64>) -> M3<T::V> {
    let mut out = [[v.splat(0.0); 3]; 3];
    for r in 0..3 {
        for c in 0..3 {
            out[r][c] = v.splat(m[(r, c)]);
        }
    }
    out
}

#[inline(always)]
fn add3<V: Vf64<K>, const K: usize>(a: &V3<V>, b: &V3<V>) -> V3<V> {
    [a[0].add(b[0]), a[1].add(b[1]), a[2].add(b[2])]
}

#[inline(always)]
fn sub3<V: Vf64<K>, const K: usize>(a: &V3<V>, b: &V3<V>) -> V3<V> {
    [a[0].sub(b[0]), a[1].sub(b[1]), a[2].sub(b[2])]
}

/// `a * s` componentwise (nalgebra's vector times scalar).
#[inline(always)]
fn scale3<V: Vf64<K>, const K: usize>(a: &V3<V>, s: V) -> V3<V> {
    [a[0].mul(s), a[1].mul(s), a[2].mul(s)]
}

/// nalgebra's `cross`.
#[inline(always)]
fn cross<V: Vf64<K>, const K: usize>(a: &V3<V>, b: &V3<V>) -> V3<V> {
    [
        a[1].mul(b[2]).sub(a[2].mul(b[1])),
        a[2].mul(b[0]).sub(a[0].mul(b[2])),
        a[0].mul(b[1]).sub(a[1].mul(b[0])),
    ]
}

/// nalgebra's `dot` of two fixed 3-vectors: `(a0 b0 + a1 b1) + a2 b2`.
#[inline(always)]
fn dot3<V: Vf64<K>, const K: usize>(a: &V3<V>, b: &V3<V>) -> V {
    a[0].mul(b[0]).add(a[1].mul(b[1])).add(a[2].mul(b[2]))
}

/// `m * x` as nalgebra's gemv takes it: column by column, `(m0 x0 + m1 x1) + m2 x2`.
#[inline(always)]
fn mat_vec<V: Vf64<K>, const K: usize>(m: &M3<V>, x: &V3<V>) -> V3<V> {
    let mut out = *x;
    for r in 0..3 {
        out[r] = m[r][0]
            .mul(x[0])
            .add(m[r][1].mul(x[1]))
            .add(m[r][2].mul(x[2]));
    }
    out
}

/// `m.tr_mul(x)`: the dot product of each column of `m` with `x`.
#[inline(always)]
fn mat_tr_vec<V: Vf64<K>, const K: usize>(m: &M3<V>, x: &V3<V>) -> V3<V> {
    let mut out = *x;
    for c in 0..3 {
        out[c] = m[0][c]
            .mul(x[0])
            .add(m[1][c].mul(x[1]))
            .add(m[2][c].mul(x[2]));
    }
    out
}

/// `a * b` (3x3) as nalgebra's gemm takes it: each column of the product by gemv.
#[inline(always)]
fn mat_mat<V: Vf64<K>, const K: usize>(a: &M3<V>, b: &M3<V>) -> M3<V> {
    let mut out = *a;
    for c in 0..3 {
        let col = mat_vec(a, &[b[0][c], b[1][c], b[2][c]]);
        for r in 0..3 {
            out[r][c] = col[r];
        }
    }
    out
}

/// `x * s` for a scalar lane vector `s` times a constant matrix, entry by entry.
#[inline(always)]
fn mat_scale<T: Isa<K>, const K: usize>(v: T, m: &Matrix3<f64>, s: T::V) -> M3<T::V> {
    let mut out = [[s; 3]; 3];
    for r in 0..3 {
        for c in 0..3 {
            out[r][c] = v.splat(m[(r, c)]).mul(s);
        }
    }
    out
}

#[inline(always)]
fn mat_add<V: Vf64<K>, const K: usize>(a: &M3<V>, b: &M3<V>) -> M3<V> {
    let mut out = *a;
    for r in 0..3 {
        for c in 0..3 {
            out[r][c] = a[r][c].add(b[r][c]);
        }
    }
    out
}

/// `-x` (exact for every non-NaN lane; a NaN stays NaN).
#[inline(always)]
fn neg<T: Isa<K>, const K: usize>(v: T, x: T::V) -> T::V {
    x.mul(v.splat(-1.0))
}

/// The link transforms of K states (`kinematics.rs`'s `Kin` in lanes).
struct KinV<V, const N: usize> {
    rot: [M3<V>; N],
    r: [V3<V>; N],
    rz: [PlanarV<V>; N],
}

/// A spatial motion `(w, v)` or force `(n, f)` in lanes (spatial.rs).
#[derive(Clone, Copy)]
struct Pair<V> {
    a: V3<V>,
    b: V3<V>,
}

/// `link_transform_sc` lane-wise.
#[inline(always)]
fn link_transform_v<T: Isa<K>, const K: usize>(
    v: T,
    l: &LinkConst,
    st: T::V,
    ct: T::V,
) -> (M3<T::V>, V3<T::V>) {
    if let Some((r0, p0)) = &l.origin {
        // r0 * (I + k st + k k (1 - ct)), k = [s_w]
        let k = super::spatial::skew(&l.s_w);
        let kk = k * k;
        let id = splat33(v, &Matrix3::identity());
        let a = mat_add(&id, &mat_scale(v, &k, st));
        let a = mat_add(&a, &mat_scale(v, &kk, v.splat(1.0).sub(ct)));
        return (mat_mat(&splat33(v, r0), &a), splat3(v, p0));
    }
    let (ca, sa) = (v.splat(l.ca), v.splat(l.sa));
    let zero = v.splat(0.0);
    if l.modified {
        (
            [
                [ct, neg(v, st), zero],
                [ca.mul(st), ca.mul(ct), v.splat(-l.sa)],
                [sa.mul(st), sa.mul(ct), ca],
            ],
            [v.splat(l.a), v.splat(-l.sa * l.d), v.splat(l.ca * l.d)],
        )
    } else {
        (
            [
                [ct, neg(v, st).mul(ca), st.mul(sa)],
                [st, ct.mul(ca), neg(v, ct).mul(sa)],
                [zero, sa, ca],
            ],
            [v.splat(l.a).mul(ct), v.splat(l.a).mul(st), v.splat(l.d)],
        )
    }
}

/// Body inertia of [`BodyInertia`] in lanes (each lane its own chain's: plant variants may
/// differ in mass, centre of mass and inertia).
#[derive(Clone, Copy)]
struct BodyV<V> {
    m: V,
    h: V3<V>,
    i: SymV<V>,
}

/// [`Sym3`] in lanes.
#[derive(Clone, Copy)]
struct SymV<V> {
    xx: V,
    yy: V,
    zz: V,
    xy: V,
    yz: V,
    xz: V,
}

/// `Sym3::add_assign` lane-wise.
#[inline(always)]
fn sym_add_assign<V: Vf64<K>, const K: usize>(s: &mut SymV<V>, o: &SymV<V>) {
    s.xx = s.xx.add(o.xx);
    s.yy = s.yy.add(o.yy);
    s.zz = s.zz.add(o.zz);
    s.xy = s.xy.add(o.xy);
    s.yz = s.yz.add(o.yz);
    s.xz = s.xz.add(o.xz);
}

/// `Sym3::rot_z` lane-wise.
#[inline(always)]
fn rot_z<T: Isa<K>, const K: usize>(v: T, s: &SymV<T::V>, r: &PlanarV<T::V>) -> SymV<T::V> {
    let half = v.splat(0.5);
    let mean = half.mul(s.xx.add(s.yy));
    let dif = half.mul(s.xx.sub(s.yy));
    let a = r.c2.mul(dif).sub(r.s2.mul(s.xy));
    SymV {
        xx: mean.add(a),
        yy: mean.sub(a),
        xy: r.s2.mul(dif).add(r.c2.mul(s.xy)),
        xz: r.c.mul(s.xz).sub(r.s.mul(s.yz)),
        yz: r.s.mul(s.xz).add(r.c.mul(s.yz)),
        zz: s.zz,
    }
}

/// `Sym3::rot_x` lane-wise, by the constant rotation `r`.
#[inline(always)]
fn rot_x<T: Isa<K>, const K: usize>(v: T, s: &SymV<T::V>, r: &Planar) -> SymV<T::V> {
    let half = v.splat(0.5);
    let (c, sn, c2, s2) = (v.splat(r.c), v.splat(r.s), v.splat(r.c2), v.splat(r.s2));
    let mean = half.mul(s.yy.add(s.zz));
    let dif = half.mul(s.yy.sub(s.zz));
    let a = c2.mul(dif).sub(s2.mul(s.yz));
    SymV {
        yy: mean.add(a),
        zz: mean.sub(a),
        yz: s2.mul(dif).add(c2.mul(s.yz)),
        xy: c.mul(s.xy).sub(sn.mul(s.xz)),
        xz: sn.mul(s.xy).add(c.mul(s.xz)),
        xx: s.xx,
    }
}

/// `Sym3::rot` lane-wise, by the constant rotation `r`.
#[inline(always)]
fn rot_sym_general<T: Isa<K>, const K: usize>(
    v: T,
    s: &SymV<T::V>,
    r: &Matrix3<f64>,
) -> SymV<T::V> {
    let sm = [[s.xx, s.xy, s.xz], [s.xy, s.yy, s.yz], [s.xz, s.yz, s.zz]];
    let t = mat_mat(&splat33(v, r), &sm);
    let rr = splat33(v, r);
    SymV {
        xx: row_dot(&t, &rr, 0, 0),
        yy: row_dot(&t, &rr, 1, 1),
        zz: row_dot(&t, &rr, 2, 2),
        xy: row_dot(&t, &rr, 0, 1),
        yz: row_dot(&t, &rr, 1, 2),
        xz: row_dot(&t, &rr, 0, 2),
    }
}

/// `t[a][0] r[b][0] + t[a][1] r[b][1] + t[a][2] r[b][2]`, left to right.
#[inline(always)]
fn row_dot<V: Vf64<K>, const K: usize>(t: &M3<V>, r: &M3<V>, a: usize, b: usize) -> V {
    t[a][0]
        .mul(r[b][0])
        .add(t[a][1].mul(r[b][1]))
        .add(t[a][2].mul(r[b][2]))
}

/// The [`BodyInertia`] of K chains in lanes, lane l = `bodies[l]`.
#[inline(always)]
fn body_lanes<T: Isa<K>, const K: usize>(v: T, bodies: &[&BodyInertia; K]) -> BodyV<T::V> {
    let rows: [[f64; 10]; K] = std::array::from_fn(|l| {
        let (b, i) = (bodies[l], &bodies[l].i);
        [b.m, b.h.x, b.h.y, b.h.z, i.xx, i.yy, i.zz, i.xy, i.yz, i.xz]
    });
    let [m, hx, hy, hz, xx, yy, zz, xy, yz, xz] = v.columns_of(&rows);
    BodyV {
        m,
        h: [hx, hy, hz],
        i: SymV {
            xx,
            yy,
            zz,
            xy,
            yz,
            xz,
        },
    }
}

/// `Planar::z` (`Rz v`) lane-wise.
#[inline(always)]
fn pz<V: Vf64<K>, const K: usize>(r: &PlanarV<V>, x: &V3<V>) -> V3<V> {
    [
        r.c.mul(x[0]).sub(r.s.mul(x[1])),
        r.s.mul(x[0]).add(r.c.mul(x[1])),
        x[2],
    ]
}

/// `JointConst::rot_v` lane-wise: `Rx` when `X`, the placement matrix otherwise.
#[inline(always)]
fn rot_v<T: Isa<K>, const K: usize, const X: bool>(v: T, j: &JointConst, x: &V3<T::V>) -> V3<T::V> {
    if X {
        let (c, s) = (v.splat(j.rx.c), v.splat(j.rx.s));
        [
            x[0],
            c.mul(x[1]).sub(s.mul(x[2])),
            s.mul(x[1]).add(c.mul(x[2])),
        ]
    } else {
        mat_vec(&splat33(v, &j.r), x)
    }
}

/// `JointConst::inertia_to_parent` lane-wise.
#[inline(always)]
fn inertia_to_parent<T: Isa<K>, const K: usize, const X: bool>(
    v: T,
    j: &JointConst,
    rz: &PlanarV<T::V>,
    b: &BodyV<T::V>,
) -> BodyV<T::V> {
    let h = rot_v::<T, K, X>(v, j, &pz(rz, &b.h));
    let iz = rot_z(v, &b.i, rz);
    let i = if X {
        rot_x(v, &iz, &j.rx)
    } else {
        rot_sym_general(v, &iz, &j.r)
    };
    shifted(v, &BodyV { m: b.m, h, i }, &j.p)
}

/// `BodyInertia::shifted` lane-wise (`p` constant).
#[inline(always)]
fn shifted<T: Isa<K>, const K: usize>(v: T, b: &BodyV<T::V>, p: &Vector3<f64>) -> BodyV<T::V> {
    let pv = splat3(v, p);
    // nalgebra's `p * m`: each component times the mass.
    let mpv = scale3(&pv, b.m);
    let g = add3(&mpv, &b.h);
    let diag = dot3(&pv, &mpv).add(v.splat(2.0).mul(dot3(&pv, &b.h)));
    let (i, h) = (&b.i, &b.h);
    BodyV {
        m: b.m,
        h: g,
        i: SymV {
            xx: i.xx.add(diag).sub(pv[0].mul(g[0])).sub(h[0].mul(pv[0])),
            yy: i.yy.add(diag).sub(pv[1].mul(g[1])).sub(h[1].mul(pv[1])),
            zz: i.zz.add(diag).sub(pv[2].mul(g[2])).sub(h[2].mul(pv[2])),
            xy: i.xy.sub(pv[0].mul(g[1])).sub(h[0].mul(pv[1])),
            yz: i.yz.sub(pv[1].mul(g[2])).sub(h[1].mul(pv[2])),
            xz: i.xz.sub(pv[0].mul(g[2])).sub(h[0].mul(pv[2])),
        },
    }
}

/// `JointConst::force_to_parent` lane-wise.
#[inline(always)]
fn force_to_parent<T: Isa<K>, const K: usize, const X: bool>(
    v: T,
    j: &JointConst,
    rz: &PlanarV<T::V>,
    n: &V3<T::V>,
    f: &V3<T::V>,
) -> (V3<T::V>, V3<T::V>) {
    let f1 = rot_v::<T, K, X>(v, j, &pz(rz, f));
    let n1 = add3(
        &rot_v::<T, K, X>(v, j, &pz(rz, n)),
        &cross(&splat3(v, &j.p), &f1),
    );
    (n1, f1)
}

/// The parameters plant variants change (docs/rig.md §9.6: link masses, centres of mass,
/// inertias, viscous and Coulomb friction) of K chains in lanes, lane l = chain l, for
/// [`SerialChain::forward_dynamics_v`]: built once per lockstep chunk by
/// [`SerialChain::dynamics_lanes`].
#[derive(Clone, Copy)]
pub struct ChainDynV<V, const N: usize> {
    /// Link masses, kg.
    m: [V; N],
    /// First moments `m c` about the link-frame origins, kg m.
    h: [V3<V>; N],
    /// Rotational inertias about the link-frame origins, kg m^2.
    i_o: [M3<V>; N],
    /// The links' body inertias in joint frames (`frames.rs`).
    body: [BodyV<V>; N],
    /// Viscous friction coefficients, N m s/rad.
    fv: [V; N],
    /// Coulomb friction levels, N m.
    fc: [V; N],
}

impl<const N: usize> SerialChain<N> {
    /// Whether `other` has this chain's kinematics and everything else the lane dynamics
    /// read from the chain itself rather than from [`ChainDynV`] (link geometry, joint
    /// frames, gravity, armature): then `self.forward_dynamics_v` with
    /// `dynamics_lanes(.., [.., other, ..])` gives `other`'s lane its own dynamics, bit for bit.
    pub fn same_kinematics(&self, other: &SerialChain<N>) -> bool {
        let link = |a: &LinkConst, b: &LinkConst| {
            (
                a.modified, a.a, a.d, a.ca, a.sa, a.offset, a.s_w, a.s_v, a.origin,
            ) == (
                b.modified, b.a, b.d, b.ca, b.sa, b.offset, b.s_w, b.s_v, b.origin,
            )
        };
        let joint =
            |a: &JointConst, b: &JointConst| (a.rot, a.rx, a.r, a.p) == (b.rot, b.rx, b.r, b.p);
        self.links.iter().zip(&other.links).all(|(a, b)| link(a, b))
            && self
                .joints
                .iter()
                .zip(&other.joints)
                .all(|(a, b)| joint(a, b))
            && self.placements_x == other.placements_x
            && self.gravity == other.gravity
            && self.armature == other.armature
    }

    /// The masses, centres of mass, inertias and friction of `chains` in K lanes, lane l =
    /// `chains[l]` (chains with one kinematics, [`SerialChain::same_kinematics`]; for K
    /// candidates on one chain, the same chain in every lane).
    #[inline(always)]
    pub fn dynamics_lanes<T: Isa<K>, const K: usize>(
        v: T,
        chains: &[&SerialChain<N>; K],
    ) -> ChainDynV<T::V, N> {
        let mut m = [[0.0; K]; N];
        let mut h = [[[0.0; K]; 3]; N];
        let mut io = [[[[0.0; K]; 3]; 3]; N];
        let mut fv = [[0.0; K]; N];
        let mut fc = [[0.0; K]; N];
        for l in 0..K {
            let c = chains[l];
            for i in 0..N {
                let link = &c.links[i];
                m[i][l] = link.m;
                for r in 0..3 {
                    h[i][r][l] = link.h[r];
                    for k in 0..3 {
                        io[i][r][k][l] = link.i_o[(r, k)];
                    }
                }
                fv[i][l] = c.fv[i];
                fc[i][l] = c.fc[i];
            }
        }
        let z = v.splat(0.0);
        let zb = BodyV {
            m: z,
            h: [z; 3],
            i: SymV {
                xx: z,
                yy: z,
                zz: z,
                xy: z,
                yz: z,
                xz: z,
            },
        };
        let mut out = ChainDynV {
            m: [z; N],
            h: [[z; 3]; N],
            i_o: [[[z; 3]; 3]; N],
            body: [zb; N],
            fv: [z; N],
            fc: [z; N],
        };
        for i in 0..N {
            out.m[i] = v.load(&m[i]);
            for r in 0..3 {
                out.h[i][r] = v.load(&h[i][r]);
                for k in 0..3 {
                    out.i_o[i][r][k] = v.load(&io[i][r][k]);
                }
            }
            let mut bodies = [&chains[0].joints[i].body; K];
            for l in 0..K {
                bodies[l] = &chains[l].joints[i].body;
            }
            out.body[i] = body_lanes(v, &bodies);
            out.fv[i] = v.load(&fv[i]);
            out.fc[i] = v.load(&fc[i]);
        }
        out
    }

    /// [`crate::RobotModel::forward_dynamics`] for K states at once (lane l: angles `q[i]`
    /// rad, velocities `qd[i]` rad/s, torques `tau[i]` N m of joint i) of this chain's
    /// kinematics with the dynamic parameters `p` (lane l: chain l of
    /// [`SerialChain::dynamics_lanes`]), bitwise equal lane by lane to that chain's: q'' in
    /// rad/s^2, NaN in a lane whose M(q) is not positive definite (see the module docs).
    #[inline(always)]
    pub fn forward_dynamics_v<T: Isa<K>, const K: usize>(
        &self,
        v: T,
        p: &ChainDynV<T::V, N>,
        q: &[T::V; N],
        qd: &[T::V; N],
        tau: &[T::V; N],
    ) -> [T::V; N] {
        let kin = self.kinematics_v(v, q);
        let bias = self.rnea_bias_v(v, p, &kin, qd);
        let mut rhs = *tau;
        let (one, zero) = (v.splat(1.0), v.splat(0.0));
        for i in 0..N {
            // RobotModel::friction: fv q' + fc sgn(q'), sgn(0) = q' * 0.
            let x = qd[i];
            let sg = v.select(
                x.gt(zero),
                one,
                v.select(x.lt(zero), v.splat(-1.0), x.mul(zero)),
            );
            let fr = p.fv[i].mul(x).add(p.fc[i].mul(sg));
            rhs[i] = tau[i].sub(bias[i]).sub(fr);
        }
        let mut m = if self.placements_x {
            self.crba_v::<T, K, true>(v, p, &kin.rz)
        } else {
            self.crba_v::<T, K, false>(v, p, &kin.rz)
        };
        cholesky_solve(v, &mut m, rhs)
    }

    /// `kinematics` lane-wise.
    #[inline(always)]
    fn kinematics_v<T: Isa<K>, const K: usize>(&self, v: T, q: &[T::V; N]) -> KinV<T::V, N> {
        let z = v.splat(0.0);
        let mut kin = KinV {
            rot: [[[z; 3]; 3]; N],
            r: [[z; 3]; N],
            rz: [PlanarV {
                c: z,
                s: z,
                c2: z,
                s2: z,
            }; N],
        };
        for i in 0..N {
            let l = &self.links[i];
            let (st, ct) = sin_cos_v(v, q[i].add(v.splat(l.offset)));
            (kin.rot[i], kin.r[i]) = link_transform_v(v, l, st, ct);
            kin.rz[i] = planar(v, st, ct);
        }
        kin
    }

    /// `rnea_kin(kin, qd, None, true)` lane-wise: the bias `C(q, q') q' + g(q)`, N m.
    #[inline(always)]
    fn rnea_bias_v<T: Isa<K>, const K: usize>(
        &self,
        v: T,
        p: &ChainDynV<T::V, N>,
        kin: &KinV<T::V, N>,
        qd: &[T::V; N],
    ) -> [T::V; N] {
        let z = v.splat(0.0);
        let zero3 = [z; 3];
        let mut f = [Pair { a: zero3, b: zero3 }; N];
        let mut pv = Pair { a: zero3, b: zero3 };
        let g = -self.gravity;
        let mut pa = Pair {
            a: zero3,
            b: splat3(v, &g),
        };
        for i in 0..N {
            let l = &self.links[i];
            let (sw, sv) = (splat3(v, &l.s_w), splat3(v, &l.s_v));
            let vj = Pair {
                a: scale3(&sw, qd[i]),
                b: scale3(&sv, qd[i]),
            };
            let vi0 = motion_in(&kin.rot[i], &kin.r[i], &pv);
            let vi = Pair {
                a: add3(&vi0.a, &vj.a),
                b: add3(&vi0.b, &vj.b),
            };
            let ai0 = motion_in(&kin.rot[i], &kin.r[i], &pa);
            // vi x_m vj
            let cm = Pair {
                a: cross(&vi.a, &vj.a),
                b: add3(&cross(&vi.a, &vj.b), &cross(&vi.b, &vj.a)),
            };
            let ai = Pair {
                a: add3(&ai0.a, &cm.a),
                b: add3(&ai0.b, &cm.b),
            };
            let (m, h, io) = (p.m[i], p.h[i], p.i_o[i]);
            let ia = inertia_mul(&m, &h, &io, &ai);
            let iv = inertia_mul(&m, &h, &io, &vi);
            // vi x_f (I vi)
            let cf = Pair {
                a: add3(&cross(&vi.a, &iv.a), &cross(&vi.b, &iv.b)),
                b: cross(&vi.a, &iv.b),
            };
            f[i] = Pair {
                a: add3(&ia.a, &cf.a),
                b: add3(&ia.b, &cf.b),
            };
            pv = vi;
            pa = ai;
        }
        let mut tau = [z; N];
        for i in (0..N).rev() {
            let l = &self.links[i];
            tau[i] = dot3(&splat3(v, &l.s_w), &f[i].a).add(dot3(&splat3(v, &l.s_v), &f[i].b));
            if i > 0 {
                let rot = &kin.rot[i];
                let ff = mat_vec(rot, &f[i].b);
                let n = add3(&mat_vec(rot, &f[i].a), &cross(&kin.r[i], &ff));
                f[i - 1].a = add3(&f[i - 1].a, &n);
                f[i - 1].b = add3(&f[i - 1].b, &ff);
            }
        }
        tau
    }

    /// `crba_in::<X>` lane-wise: M(q) with the armature, kg m^2 (the lower triangle is
    /// what the Cholesky factor reads; the whole matrix is filled as the scalar code does).
    #[inline(always)]
    fn crba_v<T: Isa<K>, const K: usize, const X: bool>(
        &self,
        v: T,
        p: &ChainDynV<T::V, N>,
        rz: &[PlanarV<T::V>; N],
    ) -> [[T::V; N]; N] {
        let z = v.splat(0.0);
        let mut ic = p.body;
        let mut n = [[z; 3]; N];
        let mut f = [[z; 3]; N];
        let mut m = [[z; N]; N];
        for i in (0..N).rev() {
            let b = &ic[i];
            n[i] = [b.i.xz, b.i.yz, b.i.zz];
            f[i] = [neg(v, b.h[1]), b.h[0], z];
            m[i][i] = n[i][2].add(v.splat(self.armature[i]));
            if i > 0 {
                let outer = inertia_to_parent::<T, K, X>(v, &self.joints[i], &rz[i], &ic[i]);
                let p = &mut ic[i - 1];
                p.m = p.m.add(outer.m);
                p.h = add3(&p.h, &outer.h);
                sym_add_assign(&mut p.i, &outer.i);
            }
        }
        for j in (1..N).rev() {
            let x = &self.joints[j];
            for i in j..N {
                (n[i], f[i]) = force_to_parent::<T, K, X>(v, x, &rz[j], &n[i], &f[i]);
                m[j - 1][i] = n[i][2];
                m[i][j - 1] = n[i][2];
            }
        }
        m
    }
}

/// `Kin::motion_in` lane-wise: a motion in parent coordinates to child coordinates.
#[inline(always)]
fn motion_in<V: Vf64<K>, const K: usize>(rot: &M3<V>, r: &V3<V>, m: &Pair<V>) -> Pair<V> {
    Pair {
        a: mat_tr_vec(rot, &m.a),
        b: mat_tr_vec(rot, &sub3(&m.b, &cross(r, &m.a))),
    }
}

/// `Inertia::mul` lane-wise: the momentum `(I w + h x v, v m - h x w)`.
#[inline(always)]
fn inertia_mul<V: Vf64<K>, const K: usize>(m: &V, h: &V3<V>, io: &M3<V>, x: &Pair<V>) -> Pair<V> {
    Pair {
        a: add3(&mat_vec(io, &x.a), &cross(h, &x.b)),
        b: sub3(&scale3(&x.b, *m), &cross(h, &x.a)),
    }
}

/// nalgebra's `cholesky()` then `solve(rhs)` on the lower triangle of `a`, lane-wise:
/// the factor column by column (`a_rj - a_jk a_rk` for k < j, the square root of the
/// diagonal, the column below divided by it), forward substitution, then back substitution
/// with dot products summed from 0 (nalgebra's dynamic-size `dot`). A lane whose pivot is
/// not > 0 (or NaN) gets NaN, as `forward_dynamics_crba` returns when the factor fails.
#[inline(always)]
fn cholesky_solve<T: Isa<K>, const K: usize, const N: usize>(
    v: T,
    a: &mut [[T::V; N]; N],
    mut b: [T::V; N],
) -> [T::V; N] {
    let zero = v.splat(0.0);
    // Lanes whose factor failed (all bits clear: none).
    let mut bad = zero.lt(zero);
    for j in 0..N {
        for k in 0..j {
            let factor = a[j][k];
            for r in j..N {
                a[r][j] = a[r][j].sub(factor.mul(a[r][k]));
            }
        }
        let diag = a[j][j];
        bad = bad.or(zero.eq(zero).and_not(diag.gt(zero)));
        let denom = diag.sqrt();
        a[j][j] = denom;
        for r in j + 1..N {
            a[r][j] = a[r][j].div(denom);
        }
    }
    for i in 0..N {
        let coeff = b[i].div(a[i][i]);
        b[i] = coeff;
        for r in i + 1..N {
            b[r] = b[r].sub(coeff.mul(a[r][i]));
        }
    }
    for i in (0..N).rev() {
        let mut dot = zero;
        for r in i + 1..N {
            dot = dot.add(a[r][i].mul(b[r]));
        }
        b[i] = b[i].sub(dot).div(a[i][i]);
    }
    if bad.bits() != 0 {
        let nan = v.splat(f64::NAN);
        for x in &mut b {
            *x = v.select(bad, nan, *x);
        }
    }
    b
}

#[cfg(target_arch = "x86_64")]
impl<const N: usize> SerialChain<N> {
    /// [`SerialChain::forward_dynamics_v`] compiled with AVX2 (four lanes), into `out`.
    ///
    /// # Safety
    /// The processor must have AVX2 (holding `v` proves it).
    #[target_feature(enable = "avx2")]
    #[inline(never)]
    pub unsafe fn forward_dynamics_avx2(
        &self,
        v: lanes::Avx2,
        p: &ChainDynV<lanes::F64x4, N>,
        q: &[lanes::F64x4; N],
        qd: &[lanes::F64x4; N],
        tau: &[lanes::F64x4; N],
        out: &mut [lanes::F64x4; N],
    ) {
        *out = self.forward_dynamics_v(v, p, q, qd, tau);
    }

    /// [`SerialChain::forward_dynamics_v`] compiled with AVX-512 (eight lanes), into `out`.
    ///
    /// # Safety
    /// The processor must have AVX-512F and AVX2 (holding `v` proves it).
    #[target_feature(enable = "avx512f,avx2")]
    #[inline(never)]
    pub unsafe fn forward_dynamics_avx512(
        &self,
        v: lanes::Avx512,
        p: &ChainDynV<lanes::F64x8, N>,
        q: &[lanes::F64x8; N],
        qd: &[lanes::F64x8; N],
        tau: &[lanes::F64x8; N],
        out: &mut [lanes::F64x8; N],
    ) {
        *out = self.forward_dynamics_v(v, p, q, qd, tau);
    }
}
