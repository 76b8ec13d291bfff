//! Feedback parts of the control laws (11) and (16) behind the [`Controller`] trait.
//!
//! The simulator adds the feedforward `M(qd) qd'' + C(qd, qd') qd' + g(qd) + Fv qd'` (from the
//! controller's nominal model, precomputed per stage time) and saturates the sum.

use robot::Vector;

/// Feedback part of a control law. Errors in SI: `e = qd - q` (rad), `ed = qd' - q'` (rad/s);
/// returns N m. Must not allocate (it runs at every integrator stage).
pub trait Controller<const N: usize>: Send + Sync {
    /// Feedback torque for the tracking errors, N m.
    fn feedback(&self, e: &Vector<N>, ed: &Vector<N>) -> Vector<N>;
}

impl<const N: usize, C: Controller<N> + ?Sized> Controller<N> for Box<C> {
    #[inline(always)]
    fn feedback(&self, e: &Vector<N>, ed: &Vector<N>) -> Vector<N> {
        (**self).feedback(e, ed)
    }
}

impl<const N: usize, C: Controller<N> + ?Sized> Controller<N> for &C {
    #[inline(always)]
    fn feedback(&self, e: &Vector<N>, ed: &Vector<N>) -> Vector<N> {
        (**self).feedback(e, ed)
    }
}

/// PD part of (11): `Kp e + Kv ed` with diagonal gains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PdFf<const N: usize> {
    /// Proportional gains, N m/rad.
    pub kp: Vector<N>,
    /// Derivative gains, N m s/rad.
    pub kv: Vector<N>,
}

impl<const N: usize> PdFf<N> {
    /// PD+ff with the diagonal gains `kp` (N m/rad) and `kv` (N m s/rad).
    pub fn new(kp: Vector<N>, kv: Vector<N>) -> Self {
        PdFf { kp, kv }
    }
}

impl<const N: usize> Controller<N> for PdFf<N> {
    #[inline(always)]
    fn feedback(&self, e: &Vector<N>, ed: &Vector<N>) -> Vector<N> {
        self.kp.component_mul(e) + self.kv.component_mul(ed)
    }
}

/// SFC part of (16): `Phi = [phi_1(deg(e_1), deg(ed_1)), ...]`, one SFC per joint.
///
/// docs/control-laws.md §3 Decision (units): each SFC takes the position error in deg and the velocity error
/// in deg/s, and returns N m.
#[derive(Clone, Debug)]
pub struct SfcFf<const N: usize> {
    sfcs: [sfc::Sfc; N],
}

impl<const N: usize> SfcFf<N> {
    /// SFC+ff with one validated SFC per joint.
    pub fn new(sfcs: [sfc::Sfc; N]) -> Self {
        SfcFf { sfcs }
    }

    /// The per-joint SFCs.
    pub fn sfcs(&self) -> &[sfc::Sfc; N] {
        &self.sfcs
    }
}

impl<const N: usize> Controller<N> for SfcFf<N> {
    #[inline(always)]
    fn feedback(&self, e: &Vector<N>, ed: &Vector<N>) -> Vector<N> {
        // A plain loop over the const N (unrolled), not `from_fn`, whose closure kept the
        // two phi evaluations out of line.
        let mut out = Vector::<N>::zeros();
        for i in 0..N {
            out[i] = self.sfcs[i].phi(e[i].to_degrees(), ed[i].to_degrees());
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pd_feedback_and_forwarding() {
        let pd = crate::testing::paper_pd();
        let e = Vector::<2>::new(0.1, -0.2);
        let ed = Vector::<2>::new(-1.0, 0.5);
        let u = pd.feedback(&e, &ed);
        assert!((u[0] - (7.07137 - 16.1162)).abs() < 1e-12);
        assert!((u[1] - (-1.90566 + 2.1885)).abs() < 1e-12);
        let boxed: Box<dyn Controller<2>> = Box::new(pd);
        assert_eq!(boxed.feedback(&e, &ed), u);
        let by_ref: &dyn Controller<2> = &pd;
        assert_eq!(Controller::feedback(&by_ref, &e, &ed), u);
    }

    /// Joint 1's SFC of the paper's SFC+ff (docs/paper-values.md §6).
    fn paper_joint1() -> sfc::Sfc {
        crate::testing::paper_sfc().sfcs()[0].clone()
    }

    #[test]
    fn sfc_inputs_are_converted_to_degrees() {
        // Hand values from Table 1: at q~ = P1 = 6.518 deg, q~' = 0 only rule (1, 0) fires,
        // r = 1, so phi = Y1 = 82.29 N m; at q~' = 122.2 deg/s, q~ = 0 only (0, 1): Y1.
        let c = SfcFf::new([paper_joint1()]);
        let e = Vector::<1>::new(6.518_f64.to_radians());
        let u = c.feedback(&e, &Vector::<1>::zeros());
        assert!((u[0] - 82.29).abs() < 1e-9, "{u}");
        let ed = Vector::<1>::new(-122.2_f64.to_radians());
        let u = c.feedback(&Vector::<1>::zeros(), &ed);
        assert!((u[0] + 82.29).abs() < 1e-9, "{u}");
        // Half way to P1 on q~ (triangle Z and trapezoid PS both 1/2): phi = Y1 / 2.
        let u = c.feedback(
            &Vector::<1>::new(3.259_f64.to_radians()),
            &Vector::<1>::zeros(),
        );
        assert!((u[0] - 41.145).abs() < 1e-9, "{u}");
        assert_eq!(c.sfcs().len(), 1);
    }
}
