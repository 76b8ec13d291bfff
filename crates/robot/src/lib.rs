//! Robot arm models and desired trajectories: what the closed loop simulates and the
//! stability analysis bounds (docs/model.md, docs/trajectory.md).
//!
//! All quantities are SI (rad, rad/s, N m, s) unless a name ends in `_deg`.
//!
//! - [`model`]: the [`RobotModel`] trait (1)-(2) and the paper's 2-DOF arm [`TwoLinkArm`]
//!   in closed form (docs/model.md §1.1).
//! - [`chain`]: serial chains of revolute joints from Denavit-Hartenberg parameters and
//!   their dynamics algorithms (docs/model.md §1.2).
//! - [`trajectory`]: the exp-sine reference (111)-(112) with analytic derivatives;
//!   [`quintic`]: quintic point-to-point segments.
//! - [`fastmath`]: an allocation-free, inlinable `sin_cos` used in the hot loop.
//! - [`linalg`]: the [`Vector`] / [`Matrix`] aliases.
//! - [`codegen`]: a chain's RNEA constants as plain arrays, for code generators (the C export).

#![warn(missing_docs)]

pub mod chain;
pub mod codegen;
pub mod fastmath;
pub mod linalg;
pub mod model;
pub mod quintic;
pub mod trajectory;
pub mod urdf;

pub use chain::{
    ChainDynV, ChainError, ChainParams, DhConvention, JointOrigin, LinkParams, SerialChain,
};
pub use codegen::{LinkTransform, RneaLink};
pub use linalg::{Matrix, Vector};
pub use model::{RobotModel, TwoLinkArm, TwoLinkParams};
pub use trajectory::{ExpSine, ExpSineJoint, TrajPoint, Trajectory};
