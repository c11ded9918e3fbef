//! The come-to-me actors on the bus; they use the science above and nothing there
//! uses them.
//!
//! - [`world_actor`]: `task.come_to_me`, the world around the walk's leg odometry and
//!   its referee, episode after episode; [`world_actor_report`]: `results.come_to_me`.
//! - [`belief_actor`]: `task.human_belief`, what the robot knows of the human, with or
//!   without context.
//! - [`expert_actor`]: `task.expert`, the hand-written expert in the learner's place.
//! - [`prior`]: `task.fql`, the generic FQL learner with q from the expert's
//!   demonstrations.
//! - [`sim_robot_actor`]: `fusion.sim_robot`, the kinematic body walking a fixed command.

pub mod belief_actor;
pub mod expert_actor;
pub mod prior;
pub mod sim_robot_actor;
pub mod world_actor;
pub mod world_actor_report;

/// Adds the come-to-me kinds to `registry`.
pub fn register(registry: &mut ambit_runtime::Registry) {
    registry
        .register::<world_actor::ComeToMeActor>()
        .register::<belief_actor::HumanBeliefActor>()
        .register::<expert_actor::ExpertActor>()
        .register::<prior::ComeToMeLearner>()
        .register::<sim_robot_actor::SimRobotActor>();
}
