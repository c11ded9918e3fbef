//! # balance: the NAO H25 model, kinematics and the whole-body QP balancer
//!
//! Pure science, no bus (the actor binding lives in `actor.rs` when present).
//!
//! - [`model`]: [`RobotModel`], a kinematic tree with inertials loaded from URDF
//!   (`robots/nao_h25_v50.urdf` is embedded as [`NAO_H25_V50_URDF`]).
//! - [`kinematics`]: [`Kinematics`], forward kinematics, frame and CoM Jacobians.
//! - [`support`]: [`SupportPolygon`], convex hull of the soles in contact.
//! - [`nullspace`]: [`NullSpace`], Householder null space used to eliminate the feet.
//! - [`error`]: [`BalanceError`].

pub mod error;
pub mod kinematics;
pub mod model;
pub mod nullspace;
pub mod support;

pub use error::BalanceError;
pub use kinematics::{BASE_DOF, Kinematics};
pub use model::{Dof, Link, LinkJoint, NAO_H25_V50_URDF, RobotModel};
pub use nullspace::NullSpace;
pub use support::{SoleRect, SupportPolygon};
