//! # balance: the NAO H25 model, kinematics and the whole-body QP balancer
//!
//! Pure science, no bus: the actor kinds that bind it to ports (`balance.qp`,
//! `balance.hula_hoop`, `balance.sim_body`) are thin wrappers in `ambit-actors`.
//!
//! - [`model`]: [`RobotModel`], a kinematic tree with inertials loaded from URDF
//!   (`robots/nao_h25_v50.urdf` is embedded as [`NAO_H25_V50_URDF`]).
//! - [`kinematics`]: [`Kinematics`], forward kinematics, frame and CoM Jacobians.
//! - [`support`]: [`SupportPolygon`], convex hull of the soles in contact.
//! - [`nullspace`]: [`NullSpace`], Householder null space used to eliminate the feet.
//! - [`config`]: [`BalanceConfig`] (weights, limits, solver tolerances; serde).
//! - [`layout`]: [`QpLayout`], the fixed index structure of the reduced QP.
//! - [`qp`]: [`BalanceQp`], the whole-body QP on clarabel (eq. 12 of the paper); its
//!   `contacts` part follows the support phase (stance/swing soles, CoM target, frames).
//! - [`plan_target`]: [`PlanTarget`], what a planner (walk, hula-hoop) asks for in its
//!   frame; the balancer reads it as a [`goal::Goal`].
//! - [`target`]: [`BalanceTarget`] (the QP's target) in, [`BalanceStep`] +
//!   [`BalanceStatus`] out.
//! - [`balancer`]: [`Balancer`], the controller `balance.qp` runs each period (goal,
//!   secant and safe-mode targets around the QP, the commanded joints, the run's
//!   [`BalanceStats`] and [`BalanceSummary`]).
//! - [`kkt`]: [`kkt_residuals`], an independent optimality check of a solve.
//! - [`lfd_report`]: [`lfd_report::TorsoPaths`], the LfD metrics of a tracked torso path.
//! - [`se3`]: [`Se3Spline`], SE(3) spline through via points within speed limits.
//! - [`hula_hoop`]: [`HulaHoop`], the checkpoints and path of NAO's hula-hoop motion;
//!   [`HulaTargets`], that path as the [`PlanTarget`] stream of `balance.hula_hoop`.
//! - [`body`]: [`IdealServoBody`] and the [`RobotBody`] interface a robot bridge implements.
//! - [`hula_run`]: [`run_hula_hoop`], the closed loop (spline -> QP -> body) and its metrics.
//! - [`recording`]: [`BalanceRecording`], the balancer's closed loop (target source ->
//!   [`Balancer`] -> body) without the bus, every input recorded for `ambit-lab bench
//!   qp`, `benches/qp.rs` and the allocation test; [`walk_run`] (walk engine targets,
//!   [`walk_target`]) and [`hula_run`] (hula-hoop targets) are its two sources.
//! - [`goal`]: [`goal::Goal`], a [`PlanTarget`] in sole frames, the secant target
//!   between two of them, the safe-mode stance.
//! - [`nao_joints`]: [`NAO_JOINTS`], NAO's 26 joint slots the model's joints fill.
//! - [`joint_map`]: [`JointMap`], model dofs <-> NAO's 26 joint slots.
//! - [`stance`]: NAO's stand posture, base pose from a sole on the ground or in the
//!   robot frame of a stance.
//! - [`error`] holds [`BalanceError`].

pub mod balancer;
pub mod body;
pub mod config;
pub mod error;
pub mod goal;
pub mod hula_hoop;
pub mod hula_run;
pub mod joint_map;
pub mod kinematics;
pub mod kkt;
pub mod layout;
pub mod lfd_report;
pub mod model;
pub mod nao_joints;
pub mod nullspace;
pub mod plan_target;
pub mod qp;
pub mod recording;
pub mod se3;
pub mod stance;
pub mod support;
pub mod target;
pub mod walk_run;

pub use balancer::{
    BalanceCommand, BalanceOutput, BalanceStats, BalanceSummary, Balancer, BodySensors,
    ClosedLoopConfig, ClosedLoopSummary, FeetMidpoint, FootPressure,
};
pub use body::{BodyStepReport, IdealServoBody, RobotBody};
pub use config::{BalanceConfig, ContactConfig, FrameTaskConfig};
pub use hula_hoop::{HULA_PATH, HulaHoop, HulaTargets};
pub use hula_run::{BalanceResults, HulaRunConfig, SolveNs, run_hula_hoop};
pub use joint_map::JointMap;
pub use kkt::{KktResiduals, kkt_residuals};
pub use layout::QpLayout;
pub use qp::{BalanceQp, StepCheck, park_timers, pose_error};
pub use recording::{BalanceRecording, RecordedPeriod, RecordedStep};
pub use se3::{Se3Spline, SpeedLimits, right_jacobian};
pub use target::{BalanceStatus, BalanceStep, BalanceTarget, ComTarget, FootTarget, FrameTarget};
pub use walk_run::{WalkRunConfig, walk_target};

pub use error::BalanceError;
pub use kinematics::{BASE_DOF, Kinematics};
pub use model::{Dof, Link, LinkJoint, NAO_H25_V50_URDF, RobotModel};
pub use nao_joints::{NAO_JOINT_COUNT, NAO_JOINTS, NaoJointSlot, nao_joint_index};
pub use nullspace::NullSpace;
pub use plan_target::{PlanFoot, PlanTarget};
pub use support::{SoleRect, SupportPolygon};
