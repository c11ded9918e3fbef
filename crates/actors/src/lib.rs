//! # ambit-actors: the thin actor kinds
//!
//! Each file binds one science type to bus ports (subscribe, convert, call, publish) and
//! holds no control logic of its own: the science lives in the crates named beside it.
//!
//! - [`core`]: generic kinds (`core.counter`, `core.relay`, `core.checker`) and the
//!   [`core::blob_port`] helpers.
//! - [`fuzzy`]: `fuzzy.engine` ([`ambit_fuzzy::FuzzyEngine`]).
//! - [`fql`]: `learning.fql` ([`ambit_learn::Fql`]), generic over an [`fql::FqlPrior`]
//!   that an application supplies (its demonstrations).
//! - [`walk`]: `walk.lipm` ([`ambit_walk::WalkEngine`]).
//! - [`balancer`]: `balance.qp` ([`ambit_balance::Balancer`]); [`hula_hoop`]:
//!   `balance.hula_hoop` ([`ambit_balance::HulaTargets`]); [`sim_body`]: `balance.sim_body`
//!   ([`ambit_balance::IdealServoBody`]); [`plan_target`]: the balancer's
//!   [`ambit_balance::PlanTarget`] <-> the bus's `BalanceTarget`.
//! - `sim_mujoco` (feature `mujoco`): `sim.mujoco` ([`ambit_mujoco`]'s `MujocoBody`), the
//!   physical NAO in place of `balance.sim_body`.
//! - [`perception`]: `perception.kinect_sim`, `perception.replay`,
//!   `perception.context_ingress` ([`ambit_perception`]).
//! - [`pose_fusion`]: `fusion.pose` ([`ambit_fusion::pose_fusion::PoseFusion`]).
//! - [`convert`]: wire messages to and from perception's and fusion's own values (those
//!   crates never see the wire types), exact both ways.
//!
//! [`registry`] holds every kind of this crate; applications add their own.

pub mod balancer;
pub mod convert;
pub mod core;
pub mod fql;
pub mod fuzzy;
pub mod hula_hoop;
pub mod perception;
pub mod plan_target;
pub mod pose_fusion;
pub mod sim_body;
#[cfg(feature = "mujoco")]
pub mod sim_mujoco;
pub mod walk;

/// Every generic actor kind (applications such as come-to-me register theirs on top).
pub fn registry() -> ambit_runtime::Registry {
    let mut r = ambit_runtime::Registry::new();
    r.register::<core::Counter>()
        .register::<core::Relay>()
        .register::<core::Checker>()
        .register::<walk::WalkActor>()
        .register::<fql::FqlActor>()
        .register::<perception::KinectSimActor>()
        .register::<perception::ReplayActor>()
        .register::<perception::ContextIngressActor>()
        .register::<pose_fusion::PoseFusionActor>()
        .register::<balancer::BalanceActor>()
        .register::<hula_hoop::HulaHoopActor>()
        .register::<sim_body::SimBodyActor>()
        .register::<fuzzy::FuzzyActor>()
        .register::<ambit_runtime::replay::ReplayActor>();
    #[cfg(feature = "mujoco")]
    r.register::<sim_mujoco::MujocoActor>();
    r
}
