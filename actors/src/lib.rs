//! # ambit-actors
//!
//! Ambit's actor families, one folder each. Every family keeps its science in plain
//! modules (no bus, no clock: unit-testable and benchable alone) and binds it to ports in
//! one thin `actor.rs`.
//!
//! - [`core`]: generic kinds (`core.counter`, `core.relay`, `core.checker`).
//! - [`perception`]: simulated Kinect v2, replay, JSON-LD context ingress over WebSocket.
//! - [`fusion`]: robot + human pose fusion in one map frame.
//! - [`fuzzy`]: fuzzylite-compatible fuzzy inference engine with FLL import/export.
//! - [`learning`]: tabular Q-learning, FQL(lambda), environments.
//! - [`balance`]: NAO H25 model, kinematics, whole-body QP balancer on clarabel.
//! - [`walk`]: 3D-LIPM / ZMP preview walk within NAO's gait limits.
//! - [`lfd`]: learning-from-demonstration metrics.
//! - [`task`]: the come-to-me world and task (simulated NAO, Kinect, criterion).
//! - `bridge` (feature `zenoh`): `bridge.zenoh`, topics across hosts over Zenoh.

pub mod balance;
#[cfg(feature = "zenoh")]
pub mod bridge;
pub mod core;
pub mod fusion;
pub mod fuzzy;
pub mod learning;
pub mod lfd;
pub mod perception;
pub mod task;
pub mod walk;

/// Every built-in actor kind.
pub fn registry() -> ambit_runtime::Registry {
    let mut r = ambit_runtime::Registry::new();
    r.register::<core::Counter>()
        .register::<core::Relay>()
        .register::<core::Checker>()
        .register::<walk::actor::WalkActor>()
        .register::<learning::FqlActor>()
        .register::<perception::actor::KinectSimActor>()
        .register::<perception::actor::ReplayActor>()
        .register::<perception::actor::ContextIngressActor>()
        .register::<fusion::actor::PoseFusionActor>()
        .register::<fusion::sim_robot_actor::SimRobotActor>()
        .register::<balance::actor::BalanceActor>()
        .register::<balance::hula_actor::HulaHoopActor>()
        .register::<balance::body_actor::SimBodyActor>()
        .register::<fuzzy::FuzzyActor>()
        .register::<task::world_actor::ComeToMeActor>()
        .register::<task::belief_actor::HumanBeliefActor>()
        .register::<task::expert_actor::ExpertActor>()
        .register::<ambit_runtime::replay::ReplayActor>();
    #[cfg(feature = "zenoh")]
    r.register::<bridge::ZenohBridge>();
    r
}
