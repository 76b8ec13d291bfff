//! Simulation plans of any supported arm, chosen at run time from the scenario: the paper's
//! closed-form 2-DOF arm, or a DH serial chain of n = 1..=7 joints. Callers write their code
//! once, generic over the model `P` and the DOF `N`, and dispatch with [`with_plan!`] or a
//! [`PlanVisitor`].

use robot::{RobotModel, SerialChain, TwoLinkArm};
use sim::SimPlan;

/// Largest DOF a `serial_chain` scenario may have.
pub const MAX_DOF: usize = 7;

/// A simulation plan of one of the supported model types and DOFs.
// A scenario holds exactly one plan, built once and never copied: the size difference of
// the variants (a few kB) costs nothing worth a box.
#[allow(missing_docs, clippy::large_enum_variant)]
pub enum AnyPlan {
    /// The paper's arm in closed form (docs/model.md §1.1).
    TwoLink(SimPlan<TwoLinkArm, 2>),
    Chain1(SimPlan<SerialChain<1>, 1>),
    Chain2(SimPlan<SerialChain<2>, 2>),
    Chain3(SimPlan<SerialChain<3>, 3>),
    Chain4(SimPlan<SerialChain<4>, 4>),
    Chain5(SimPlan<SerialChain<5>, 5>),
    Chain6(SimPlan<SerialChain<6>, 6>),
    Chain7(SimPlan<SerialChain<7>, 7>),
}

/// Runs `$body` with `$p` bound to the `&SimPlan<P, N>` inside an [`AnyPlan`] (by
/// reference), once per variant; the body is typically a call of a function generic over
/// `P: RobotModel<N>` and `const N: usize`, which infers both from `$p`.
///
/// ```ignore
/// let rms = sfc_docs::with_plan!(&scenario.plan, |p| my_generic_fn(p, &controller_doc));
/// ```
#[macro_export]
macro_rules! with_plan {
    ($plan:expr, |$p:ident| $body:expr) => {
        match $plan {
            $crate::AnyPlan::TwoLink($p) => $body,
            $crate::AnyPlan::Chain1($p) => $body,
            $crate::AnyPlan::Chain2($p) => $body,
            $crate::AnyPlan::Chain3($p) => $body,
            $crate::AnyPlan::Chain4($p) => $body,
            $crate::AnyPlan::Chain5($p) => $body,
            $crate::AnyPlan::Chain6($p) => $body,
            $crate::AnyPlan::Chain7($p) => $body,
        }
    };
}

/// Code generic over the plan's model and DOF, for [`AnyPlan::visit`].
pub trait PlanVisitor {
    /// What the visit returns.
    type Output;
    /// Called with the concrete plan.
    fn visit<P: RobotModel<N>, const N: usize>(self, plan: &SimPlan<P, N>) -> Self::Output;
}

impl AnyPlan {
    /// Calls `v` with the concrete plan.
    pub fn visit<V: PlanVisitor>(&self, v: V) -> V::Output {
        with_plan!(self, |p| v.visit(p))
    }

    /// Number of joints n.
    pub fn dof(&self) -> usize {
        with_plan!(self, |p| p.config().q0.len())
    }

    /// The plant's model kind as named in scenario documents.
    pub fn model_name(&self) -> &'static str {
        match self {
            AnyPlan::TwoLink(_) => "two_link_arm",
            _ => "serial_chain",
        }
    }

    /// The simulation's actuator limits, N m (one per joint).
    pub fn torque_limits(&self) -> Vec<f64> {
        with_plan!(self, |p| p.config().torque_limits.as_slice().to_vec())
    }

    /// Simulated time T, s.
    pub fn duration(&self) -> f64 {
        with_plan!(self, |p| p.config().duration)
    }

    /// Start of the steady-state window of the metrics, s.
    pub fn steady_state_start(&self) -> f64 {
        with_plan!(self, |p| p.config().steady_state_start)
    }

    /// This plan as a `SimPlan<P, N>`, if it is one (the plans of one scenario's plant
    /// variants have one type).
    pub fn downcast<P: RobotModel<N> + 'static, const N: usize>(&self) -> Option<&SimPlan<P, N>> {
        with_plan!(self, |p| (p as &dyn std::any::Any)
            .downcast_ref::<SimPlan<P, N>>())
    }

    /// The plan of a `two_link_arm` scenario.
    pub fn two_link(&self) -> Option<&SimPlan<TwoLinkArm, 2>> {
        match self {
            AnyPlan::TwoLink(p) => Some(p),
            _ => None,
        }
    }
}
