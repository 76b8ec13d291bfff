//! Spatial algebra of the link-frame algorithms (RNEA, energies, dM/dq): motions, forces,
//! rigid-body inertias.
//!
//! Spatial vectors are written as pairs of 3-vectors (Featherstone's notation): a motion
//! `(w, v)` is an angular velocity and the linear velocity of the point at the frame origin; a
//! force `(n, f)` is a moment about the frame origin and a force.

use super::LinkConst;
use nalgebra::{Matrix3, Vector3};

pub(super) type V3 = Vector3<f64>;
pub(super) type M3 = Matrix3<f64>;

#[derive(Clone, Copy, Debug)]
pub(super) struct Motion {
    pub(super) w: V3,
    pub(super) v: V3,
}

#[derive(Clone, Copy, Debug)]
pub(super) struct Force {
    pub(super) n: V3,
    pub(super) f: V3,
}

impl Motion {
    pub(super) const ZERO: Motion = Motion {
        w: V3::new(0.0, 0.0, 0.0),
        v: V3::new(0.0, 0.0, 0.0),
    };

    #[inline(always)]
    pub(super) fn scaled(&self, s: f64) -> Motion {
        Motion {
            w: self.w * s,
            v: self.v * s,
        }
    }

    #[inline(always)]
    pub(super) fn add(&self, o: &Motion) -> Motion {
        Motion {
            w: self.w + o.w,
            v: self.v + o.v,
        }
    }

    /// Motion cross product `self x_m o`.
    #[inline(always)]
    pub(super) fn cross_m(&self, o: &Motion) -> Motion {
        Motion {
            w: self.w.cross(&o.w),
            v: self.w.cross(&o.v) + self.v.cross(&o.w),
        }
    }

    /// Force cross product `self x_f f`.
    #[inline(always)]
    pub(super) fn cross_f(&self, f: &Force) -> Force {
        Force {
            n: self.w.cross(&f.n) + self.v.cross(&f.f),
            f: self.w.cross(&f.f),
        }
    }

    /// Power pairing `self . f`.
    #[inline(always)]
    pub(super) fn dot(&self, f: &Force) -> f64 {
        self.w.dot(&f.n) + self.v.dot(&f.f)
    }
}

impl Force {
    pub(super) const ZERO: Force = Force {
        n: V3::new(0.0, 0.0, 0.0),
        f: V3::new(0.0, 0.0, 0.0),
    };

    #[inline(always)]
    pub(super) fn add(&self, o: &Force) -> Force {
        Force {
            n: self.n + o.n,
            f: self.f + o.f,
        }
    }
}

/// Rigid-body inertia about a frame origin: mass (kg), first moment `h = m c` (kg m),
/// rotational inertia about the origin (kg m^2).
#[derive(Clone, Copy, Debug)]
pub(super) struct Inertia {
    pub(super) m: f64,
    pub(super) h: V3,
    pub(super) i: M3,
}

impl Inertia {
    #[inline(always)]
    pub(super) fn of(l: &LinkConst) -> Inertia {
        Inertia {
            m: l.m,
            h: l.h,
            i: l.i_o,
        }
    }

    /// Momentum `I v`.
    #[inline(always)]
    pub(super) fn mul(&self, v: &Motion) -> Force {
        Force {
            n: self.i * v.w + self.h.cross(&v.v),
            f: v.v * self.m - self.h.cross(&v.w),
        }
    }

    #[inline(always)]
    pub(super) fn add_assign(&mut self, o: &Inertia) {
        self.m += o.m;
        self.h += o.h;
        self.i += o.i;
    }

    /// The same body in the coordinates of a frame in which this frame has axes `rot` and
    /// origin `p`: rotate, then shift the origin,
    /// `I_new = R I R^T + m (|p|^2 1 - p p^T) + 2 (p.h') 1 - h' p^T - p h'^T`, `h' = R h`.
    #[inline(always)]
    pub(super) fn expressed_in(&self, rot: &M3, p: &V3) -> Inertia {
        let h1 = rot * self.h;
        let i1 = rot * self.i * rot.transpose();
        let diag = self.m * p.dot(p) + 2.0 * p.dot(&h1);
        let i = i1 + M3::from_diagonal_element(diag)
            - p * (p.transpose() * self.m + h1.transpose())
            - h1 * p.transpose();
        Inertia {
            m: self.m,
            h: h1 + p * self.m,
            i,
        }
    }
}

/// Skew matrix `[x]` with `[x] y = x cross y`.
#[inline(always)]
pub(super) fn skew(x: &V3) -> M3 {
    M3::new(0.0, -x.z, x.y, x.z, 0.0, -x.x, -x.y, x.x, 0.0)
}

#[inline(always)]
pub(super) fn axis(l: &LinkConst) -> Motion {
    Motion { w: l.s_w, v: l.s_v }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Unit};

    #[test]
    fn inertia_change_of_frame_matches_point_masses() {
        // Three point masses: inertia about A in A coordinates, then about B in B coordinates.
        let pts = [
            (1.0, Vector3::new(0.1, 0.2, -0.3)),
            (2.0, Vector3::new(-0.4, 0.0, 0.5)),
            (0.5, Vector3::new(0.3, -0.6, 0.1)),
        ];
        let about = |pts: &[(f64, V3)]| {
            let mut i = Inertia {
                m: 0.0,
                h: V3::zeros(),
                i: M3::zeros(),
            };
            for (m, p) in pts {
                i.m += m;
                i.h += p * *m;
                i.i += (M3::identity() * p.dot(p) - p * p.transpose()) * *m;
            }
            i
        };
        let rot =
            Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::new(1.0, -2.0, 0.5)), 0.9)
                .into_inner();
        let origin = Vector3::new(0.7, -0.2, 1.1);
        let in_b: Vec<(f64, V3)> = pts.iter().map(|(m, p)| (*m, rot * p + origin)).collect();
        let want = about(&in_b);
        let got = about(&pts).expressed_in(&rot, &origin);
        assert!((got.m - want.m).abs() < 1e-15);
        assert!((got.h - want.h).amax() < 1e-14);
        assert!((got.i - want.i).amax() < 1e-14);
    }
}
